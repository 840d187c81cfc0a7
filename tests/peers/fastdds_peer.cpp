/* An operator on eProsima Fast DDS 2.9 (C++ DDS API), with the same contract as cyclone_peer.c:
 * reports the clusters of an instance on rt/<ns>/cluster_reports until a plan on rt/<ns>/plan
 * covers them, then calls <ns>/uav_aoi_planner/replan (std_srvs/Trigger) until answered, for
 * at least 5 s even when no plan came. Exits 0 when a plan covered the reports and replan was
 * answered, 3 when only the plan came, 1 when none came within the time given. With
 * ENCLAVE_DIR, the participant is secured with that SROS2 enclave's files (the builtin PKI-DH,
 * Access-Permissions and AES-GCM-GMAC plugins, as rmw_fastrtps configures them); without, it
 * is unsecured. Only the UDPv4 transport: Fast DDS's shared memory would bypass the network
 * namespaces.
 *
 * Usage: fastdds_peer NAMESPACE FRAME_ID SECONDS CLUSTERS_FILE [ENCLAVE_DIR]
 *   CLUSTERS_FILE: one "id x y node_count" line per cluster.
 * Prints "matched after T s" when its report writer and plan reader first matched the node,
 * "plan SEQ: N waypoints" for each plan received, "covering plan T s after the first report
 * since the match", and "replan: SUCCESS MESSAGE" for the reply. */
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

// How often the reports (then the replan request) are written, and the plans read.
static const auto ROUND = std::chrono::milliseconds(500);
static const auto POLL = std::chrono::milliseconds(10);
// How long ~/replan is called, at least.
static const auto REPLAN_TIME = std::chrono::seconds(5);

static int fail(const std::string &what)
{
  std::fprintf(stderr, "fastdds_peer: %s\n", what.c_str());
  return 2;
}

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

  // The replan requester, made with the rest so that it matches during discovery.
  TypeSupport request_type(new Trigger_Request_PubSubType());
  TypeSupport response_type(new Trigger_Response_PubSubType());
  request_type.register_type(participant);
  response_type.register_type(participant);
  const std::string service = ns + "/uav_aoi_planner/replan";
  Topic *request_topic = participant->create_topic("rq" + service + "Request",
                                                   request_type.get_type_name(), TOPIC_QOS_DEFAULT);
  Topic *response_topic = participant->create_topic("rr" + service + "Reply",
                                                    response_type.get_type_name(), TOPIC_QOS_DEFAULT);
  if (request_topic == nullptr || response_topic == nullptr)
    return fail("create the replan topics");
  DataWriterQos request_qos = DATAWRITER_QOS_DEFAULT;
  request_qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
  DataReaderQos response_qos = DATAREADER_QOS_DEFAULT;
  response_qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
  DataWriter *requests = participant->create_publisher(PUBLISHER_QOS_DEFAULT)
                             ->create_datawriter(request_topic, request_qos);
  DataReader *responses = participant->create_subscriber(SUBSCRIBER_QOS_DEFAULT)
                              ->create_datareader(response_topic, response_qos);
  if (requests == nullptr || responses == nullptr)
    return fail("create the replan requester (do the permissions allow it?)");

  std::set<uint32_t> wanted;
  for (const auto &report : reports)
    wanted.insert(report.cluster_id());
  using Clock = std::chrono::steady_clock;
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
  // Phase 2: ~/replan, every ROUND until answered, for at least REPLAN_TIME (also when no plan
  // came: a refused peer's calls must go unanswered too). Requests written before the node's
  // request reader matched are lost, hence the rounds.
  deadline = std::max(deadline, Clock::now() + REPLAN_TIME);
  bool answered = false;
  std::vector<eprosima::fastrtps::rtps::SampleIdentity> asked;
  while (!answered && Clock::now() < deadline) {
    Trigger_Request_ request;
    eprosima::fastrtps::rtps::WriteParams params;
    if (requests->write(&request, params))
      asked.push_back(params.sample_identity());
    std::this_thread::sleep_for(ROUND);
    Trigger_Response_ response;
    SampleInfo info;
    while (responses->take_next_sample(&response, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data)
        continue;
      for (const auto &identity : asked)
        if (info.related_sample_identity == identity) {
          std::printf("replan: %s %s\n", response.success() ? "true" : "false",
                      response.message().c_str());
          answered = true;
        }
    }
  }
  participant->delete_contained_entities();
  factory->delete_participant(participant);
  std::printf("peer: %s; %s\n", covered ? "a plan covers the reports" : "no plan",
              answered ? "replan answered" : "no reply to replan");
  return covered ? (answered ? 0 : 3) : 1;
}
