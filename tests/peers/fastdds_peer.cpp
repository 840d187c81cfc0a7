/* An operator on eProsima Fast DDS 2.9 (C++ DDS API), with the contract of cyclone_peer.c and
 * one call more: reports the clusters of an instance on rt/<ns>/cluster_reports until a plan on
 * rt/<ns>/plan covers them, then calls <ns>/uav_aoi_planner/replan (std_srvs/Trigger) and
 * <ns>/uav_aoi_planner/set_parameters (replan_debounce_ms := 250), each until answered, for at
 * least 5 s in all even when no plan came. Exits 0 when a plan covered the reports and both
 * calls were answered, 3 when only the plan came, 1 when none came within the time given. With
 * ENCLAVE_DIR, the participant is secured with that SROS2 enclave's files (the builtin PKI-DH,
 * Access-Permissions and AES-GCM-GMAC plugins, as rmw_fastrtps configures them); without, it
 * is unsecured. Only the UDPv4 transport: Fast DDS's shared memory would bypass the network
 * namespaces.
 *
 * Usage: fastdds_peer NAMESPACE FRAME_ID SECONDS CLUSTERS_FILE [ENCLAVE_DIR]
 *   CLUSTERS_FILE: one "id x y node_count" line per cluster.
 * Prints "matched after T s" when its report writer and plan reader first matched the node,
 * "plan SEQ: N waypoints" for each plan received, "covering plan T s after the first report
 * since the match", "replan: SUCCESS MESSAGE" and "set_parameters: successful|refused REASON"
 * for the replies. */
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/WriteParams.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

#include "ros_typesPubSubTypes.h"

using namespace eprosima::fastdds::dds;
using uav_aoi_planner::msg::dds_::ClusterReport_;
using uav_aoi_planner::msg::dds_::ClusterReport_PubSubType;
using uav_aoi_planner::msg::dds_::Plan_;
using uav_aoi_planner::msg::dds_::Plan_PubSubType;
using std_srvs::srv::dds_::Trigger_Request_;
using std_srvs::srv::dds_::Trigger_Request_PubSubType;
using std_srvs::srv::dds_::Trigger_Response_;
using std_srvs::srv::dds_::Trigger_Response_PubSubType;
using rcl_interfaces::msg::dds_::Parameter_;
using rcl_interfaces::srv::dds_::SetParameters_Request_;
using rcl_interfaces::srv::dds_::SetParameters_Request_PubSubType;
using rcl_interfaces::srv::dds_::SetParameters_Response_;
using rcl_interfaces::srv::dds_::SetParameters_Response_PubSubType;
using Clock = std::chrono::steady_clock;

// How often the reports (then the replan request) are written, and the plans read.
static const auto ROUND = std::chrono::milliseconds(500);
static const auto POLL = std::chrono::milliseconds(10);
// How long the services are called, at least.
static const auto SERVICE_TIME = std::chrono::seconds(5);
// rcl_interfaces/ParameterType's PARAMETER_INTEGER, and the value set.
static const uint8_t PARAMETER_INTEGER = 2;
static const int64_t DEBOUNCE_MS_SET = 250;

static int fail(const std::string &what)
{
  std::fprintf(stderr, "fastdds_peer: %s\n", what.c_str());
  return 2;
}

// A client of one service in the Enhanced RPC-over-DDS mapping (the one ros2-client serves):
// plain requests; a reply names its request's sample identity.
class Requester {
 public:
  Requester(DomainParticipant *participant, const std::string &service, TopicDataType *request,
            TopicDataType *reply)
      : request_type_(request), reply_type_(reply)
  {
    request_type_.register_type(participant);
    reply_type_.register_type(participant);
    Topic *requests = participant->create_topic("rq" + service + "Request",
                                                request_type_.get_type_name(), TOPIC_QOS_DEFAULT);
    Topic *replies = participant->create_topic("rr" + service + "Reply",
                                               reply_type_.get_type_name(), TOPIC_QOS_DEFAULT);
    if (requests == nullptr || replies == nullptr)
      return;
    DataWriterQos request_qos = DATAWRITER_QOS_DEFAULT;
    request_qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
    DataReaderQos reply_qos = DATAREADER_QOS_DEFAULT;
    reply_qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
    writer_ = participant->create_publisher(PUBLISHER_QOS_DEFAULT)
                  ->create_datawriter(requests, request_qos);
    reader_ = participant->create_subscriber(SUBSCRIBER_QOS_DEFAULT)
                  ->create_datareader(replies, reply_qos);
  }

  bool ready() const { return writer_ != nullptr && reader_ != nullptr; }

  // Writes `request` every ROUND until a reply to one of them came (requests written before
  // the node's request reader matched are lost) or `deadline`; `show` prints the reply. True
  // when answered.
  template <typename Reply, typename Request, typename Show>
  bool call(Request request, Clock::time_point deadline, Show show)
  {
    std::vector<eprosima::fastrtps::rtps::SampleIdentity> asked;
    while (Clock::now() < deadline) {
      eprosima::fastrtps::rtps::WriteParams params;
      if (writer_->write(&request, params))
        asked.push_back(params.sample_identity());
      std::this_thread::sleep_for(ROUND);
      Reply reply;
      SampleInfo info;
      while (reader_->take_next_sample(&reply, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data)
          continue;
        for (const auto &identity : asked)
          if (info.related_sample_identity == identity) {
            show(reply);
            std::fflush(stdout);
            return true;
          }
      }
    }
    return false;
  }

 private:
  TypeSupport request_type_, reply_type_;
  DataWriter *writer_ = nullptr;
  DataReader *reader_ = nullptr;
};

static void secure(DomainParticipantQos &qos, const std::string &enclave)
{
  // Fast DDS takes file://PATH (not file:PATH), as rmw_fastrtps writes it.
  auto file = [&](const char *name) { return "file://" + enclave + "/" + name; };
  auto &properties = qos.properties().properties();
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  properties.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  properties.emplace_back(auth + "identity_ca", file("identity_ca.cert.pem"));
  properties.emplace_back(auth + "identity_certificate", file("cert.pem"));
  properties.emplace_back(auth + "private_key", file("key.pem"));
  properties.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  properties.emplace_back(access + "permissions_ca", file("permissions_ca.cert.pem"));
  properties.emplace_back(access + "governance", file("governance.p7s"));
  properties.emplace_back(access + "permissions", file("permissions.p7s"));
  properties.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

int main(int argc, char **argv)
{
  if (argc != 5 && argc != 6)
    return fail("usage: fastdds_peer NAMESPACE FRAME_ID SECONDS CLUSTERS_FILE [ENCLAVE_DIR]");
  const std::string ns = argv[1], frame_id = argv[2];
  const auto budget = std::chrono::duration<double>(std::atof(argv[3]));
  std::vector<ClusterReport_> reports;
  std::ifstream file(argv[4]);
  if (!file)
    return fail(std::string("cannot read ") + argv[4]);
  unsigned id, nodes;
  double x, y;
  while (file >> id >> x >> y >> nodes) {
    ClusterReport_ report;
    report.header().frame_id(frame_id);
    report.cluster_id(id);
    report.position().x(x);
    report.position().y(y);
    report.node_count(nodes);
    reports.push_back(report);
  }

  DomainParticipantQos participant_qos;
  participant_qos.name("fastdds_peer");
  participant_qos.transport().use_builtin_transports = false;
  participant_qos.transport().user_transports.push_back(
      std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
  if (argc == 6)
    secure(participant_qos, argv[5]);
  auto *factory = DomainParticipantFactory::get_instance();
  DomainParticipant *participant = factory->create_participant(0, participant_qos);
  if (participant == nullptr)
    return fail("create participant (are the credentials valid?)");
  TypeSupport report_type(new ClusterReport_PubSubType());
  TypeSupport plan_type(new Plan_PubSubType());
  report_type.register_type(participant);
  plan_type.register_type(participant);
  Topic *report_topic = participant->create_topic("rt" + ns + "/cluster_reports",
                                                  report_type.get_type_name(), TOPIC_QOS_DEFAULT);
  Topic *plan_topic =
      participant->create_topic("rt" + ns + "/plan", plan_type.get_type_name(), TOPIC_QOS_DEFAULT);
  if (report_topic == nullptr || plan_topic == nullptr)
    return fail("create topics");

  DataWriterQos writer_qos = DATAWRITER_QOS_DEFAULT;
  writer_qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
  writer_qos.durability().kind = VOLATILE_DURABILITY_QOS;
  // Deep enough for every report of a round: a shallower history would overwrite reports
  // before they are delivered.
  writer_qos.history().kind = KEEP_LAST_HISTORY_QOS;
  writer_qos.history().depth = std::max<int>(10, reports.size());
  DataWriter *writer =
      participant->create_publisher(PUBLISHER_QOS_DEFAULT)->create_datawriter(report_topic, writer_qos);
  DataReaderQos reader_qos = DATAREADER_QOS_DEFAULT;
  reader_qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
  reader_qos.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
  reader_qos.history().kind = KEEP_LAST_HISTORY_QOS;
  reader_qos.history().depth = 1;
  DataReader *reader =
      participant->create_subscriber(SUBSCRIBER_QOS_DEFAULT)->create_datareader(plan_topic, reader_qos);
  if (writer == nullptr)
    return fail("create writer (do the permissions allow cluster_reports?)");
  if (reader == nullptr)
    return fail("create reader (do the permissions allow plan?)");

  // The service requesters, made with the rest so that they match during discovery.
  Requester replan(participant, ns + "/uav_aoi_planner/replan", new Trigger_Request_PubSubType(),
                   new Trigger_Response_PubSubType());
  Requester set_parameters(participant, ns + "/uav_aoi_planner/set_parameters",
                           new SetParameters_Request_PubSubType(),
                           new SetParameters_Response_PubSubType());
  if (!replan.ready() || !set_parameters.ready())
    return fail("create the service requesters (do the permissions allow them?)");

  std::set<uint32_t> wanted;
  for (const auto &report : reports)
    wanted.insert(report.cluster_id());
  const auto started = Clock::now();
  const auto seconds_since = [](Clock::time_point then) {
    return std::chrono::duration<double>(Clock::now() - then).count();
  };
  const auto matched = [&] {
    PublicationMatchedStatus publication;
    SubscriptionMatchedStatus subscription;
    writer->get_publication_matched_status(publication);
    reader->get_subscription_matched_status(subscription);
    return publication.current_count > 0 && subscription.current_count > 0;
  };
  // Phase 1: the reports, every ROUND, until a plan covers them. Reports written before the
  // node's reader matched are lost (volatile), hence the rounds.
  auto deadline = started + std::chrono::duration_cast<Clock::duration>(budget);
  bool covered = false, was_matched = false;
  Clock::time_point first_report_after_match, next_round = started;
  while (!covered && Clock::now() < deadline) {
    if (!was_matched && matched()) {
      std::printf("matched after %.3f s\n", seconds_since(started));
      was_matched = true;
      first_report_after_match = next_round = Clock::now();
    }
    if (Clock::now() >= next_round) {
      for (auto &report : reports)
        writer->write(&report);
      next_round += ROUND;
    }
    std::this_thread::sleep_for(POLL);
    Plan_ plan;
    SampleInfo info;
    while (reader->take_next_sample(&plan, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data)
        continue;
      std::printf("plan %u: %zu waypoints\n", plan.plan_seq(), plan.waypoints().size());
      std::set<uint32_t> planned;
      for (const auto &waypoint : plan.waypoints())
        planned.insert(waypoint.cluster_id());
      if (planned == wanted && !covered && was_matched)
        std::printf("covering plan %.3f s after the first report since the match\n",
                    seconds_since(first_report_after_match));
      covered |= planned == wanted;
    }
    std::fflush(stdout);
  }
  // Phase 2: ~/replan, then ~/set_parameters (replan_debounce_ms := 250; its default is 200),
  // each until answered, for at least SERVICE_TIME in all (also when no plan came: a refused
  // peer's calls must go unanswered too).
  deadline = std::max(deadline, Clock::now() + SERVICE_TIME);
  bool answered = replan.call<Trigger_Response_>(Trigger_Request_(), deadline, [](const Trigger_Response_ &reply) {
    std::printf("replan: %s %s\n", reply.success() ? "true" : "false", reply.message().c_str());
  });
  SetParameters_Request_ request;
  Parameter_ parameter;
  parameter.name("replan_debounce_ms");
  parameter.value().type(PARAMETER_INTEGER);
  parameter.value().integer_value(DEBOUNCE_MS_SET);
  request.parameters().push_back(parameter);
  answered &= set_parameters.call<SetParameters_Response_>(request, deadline, [](const SetParameters_Response_ &reply) {
    for (const auto &result : reply.results())
      std::printf("set_parameters: %s %s\n", result.successful() ? "successful" : "refused",
                  result.reason().c_str());
  });
  participant->delete_contained_entities();
  factory->delete_participant(participant);
  std::printf("peer: %s; %s\n", covered ? "a plan covers the reports" : "no plan",
              answered ? "services answered" : "a service call went unanswered");
  return covered ? (answered ? 0 : 3) : 1;
}
