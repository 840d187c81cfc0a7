/* An operator on Eclipse Cyclone DDS (C API), with the same contract as fastdds_peer.cpp:
 * reports the clusters of an instance on rt/<ns>/cluster_reports until a plan on rt/<ns>/plan
 * covers them, then calls <ns>/uav_aoi_planner/replan (std_srvs/Trigger) until answered, for
 * at least 5 s even when no plan came. Exits 0 when a plan covered the reports and replan was
 * answered, 3 when only the plan came, 1 when none came within the time given. Security,
 * interfaces and the rest come from CYCLONEDDS_URI, as for any Cyclone DDS program, so the same
 * binary is a secured or an unsecured peer.
 *
 * The node serves the Enhanced RPC-over-DDS mapping: a reply names its request's sample
 * identity in its inline QoS, which Cyclone's C API does not show. This peer is the only
 * client, so any reply on the reply topic answers it.
 *
 * Usage: cyclone_peer NAMESPACE FRAME_ID SECONDS CLUSTERS_FILE
 *   CLUSTERS_FILE: one "id x y node_count" line per cluster.
 * Prints "matched after T s" when its report writer and plan reader first matched the node,
 * "plan SEQ: N waypoints" for each plan received, "covering plan T s after the first report
 * since the match", and "replan: SUCCESS MESSAGE" for the reply. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "ros_types.h"

#define MAX_CLUSTERS 1000
/* How often the reports (then the replan request) are written, and the plans read. */
#define ROUND DDS_MSECS(500)
#define POLL DDS_MSECS(10)
/* How long ~/replan is called, at least. */
#define REPLAN_TIME DDS_SECS(5)

static void fail(const char *what, dds_return_t rc)
{
  fprintf(stderr, "cyclone_peer: %s: %s\n", what, dds_strretcode(rc));
  exit(2);
}

int main(int argc, char **argv)
{
  if (argc != 5) {
    fprintf(stderr, "usage: cyclone_peer NAMESPACE FRAME_ID SECONDS CLUSTERS_FILE\n");
    return 2;
  }
  const char *ns = argv[1];
  char *frame_id = argv[2];
  double seconds = atof(argv[3]);
  static uav_aoi_planner_msg_dds__ClusterReport_ reports[MAX_CLUSTERS];
  int count = 0;
  FILE *file = fopen(argv[4], "r");
  if (file == NULL) {
    perror(argv[4]);
    return 2;
  }
  unsigned id, nodes;
  double x, y;
  while (count < MAX_CLUSTERS && fscanf(file, "%u %lf %lf %u", &id, &x, &y, &nodes) == 4) {
    reports[count].header.frame_id = frame_id;
    reports[count].cluster_id = id;
    reports[count].position.x = x;
    reports[count].position.y = y;
    reports[count].node_count = nodes;
    count++;
  }
  fclose(file);

  dds_entity_t participant = dds_create_participant(DDS_DOMAIN_DEFAULT, NULL, NULL);
  if (participant < 0)
    fail("create participant (are the credentials valid?)", participant);
  char name[256];
  snprintf(name, sizeof name, "rt%s/cluster_reports", ns);
  dds_entity_t report_topic =
      dds_create_topic(participant, &uav_aoi_planner_msg_dds__ClusterReport__desc, name, NULL, NULL);
  snprintf(name, sizeof name, "rt%s/plan", ns);
  dds_entity_t plan_topic =
      dds_create_topic(participant, &uav_aoi_planner_msg_dds__Plan__desc, name, NULL, NULL);
  if (report_topic < 0)
    fail("create topic cluster_reports", report_topic);
  if (plan_topic < 0)
    fail("create topic plan", plan_topic);

  dds_qos_t *qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  /* Deep enough for every report of a round: a shallower history would overwrite reports
   * before they are delivered. */
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, count > 10 ? count : 10);
  dds_entity_t writer = dds_create_writer(participant, report_topic, qos, NULL);
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_entity_t reader = dds_create_reader(participant, plan_topic, qos, NULL);
  dds_delete_qos(qos);
  if (writer < 0)
    fail("create writer (do the permissions allow cluster_reports?)", writer);
  if (reader < 0)
    fail("create reader (do the permissions allow plan?)", reader);

  snprintf(name, sizeof name, "rq%s/uav_aoi_planner/replanRequest", ns);
  dds_entity_t request_topic = dds_create_topic(
      participant, &std_srvs_srv_dds__Trigger_Request__desc, name, NULL, NULL);
  snprintf(name, sizeof name, "rr%s/uav_aoi_planner/replanReply", ns);
  dds_entity_t reply_topic = dds_create_topic(
      participant, &std_srvs_srv_dds__Trigger_Response__desc, name, NULL, NULL);
  if (request_topic < 0 || reply_topic < 0)
    fail("create the replan topics", request_topic < 0 ? request_topic : reply_topic);
  qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_entity_t requests = dds_create_writer(participant, request_topic, qos, NULL);
  dds_entity_t replies = dds_create_reader(participant, reply_topic, qos, NULL);
  dds_delete_qos(qos);
  if (requests < 0 || replies < 0)
    fail("create the replan requester (do the permissions allow it?)",
         requests < 0 ? requests : replies);

  dds_time_t started = dds_time();
  dds_time_t deadline = started + (dds_duration_t)(seconds * 1e9);
  /* Phase 1: the reports, every ROUND, until a plan covers them. Reports written before the
   * node's reader matched are lost (volatile), hence the rounds. */
  int covered = 0, matched = 0;
  dds_time_t first_report_after_match = 0, next_round = started;
  while (!covered && dds_time() < deadline) {
    dds_publication_matched_status_t publication;
    dds_subscription_matched_status_t subscription;
    dds_get_publication_matched_status(writer, &publication);
    dds_get_subscription_matched_status(reader, &subscription);
    if (!matched && publication.current_count > 0 && subscription.current_count > 0) {
      printf("matched after %.3f s\n", (dds_time() - started) / 1e9);
      matched = 1;
      first_report_after_match = next_round = dds_time();
    }
    if (dds_time() >= next_round) {
      for (int i = 0; i < count; i++)
        dds_write(writer, &reports[i]);
      next_round += ROUND;
    }
    dds_sleepfor(POLL);
    void *samples[1] = {NULL};
    dds_sample_info_t info[1];
    dds_return_t n;
    while ((n = dds_take(reader, samples, info, 1, 1)) > 0) {
      const uav_aoi_planner_msg_dds__Plan_ *plan = samples[0];
      if (info[0].valid_data) {
        printf("plan %u: %u waypoints\n", plan->plan_seq, plan->waypoints._length);
        int all = (int)plan->waypoints._length == count;
        for (int i = 0; all && i < count; i++) {
          int found = 0;
          for (uint32_t w = 0; w < plan->waypoints._length; w++)
            found |= plan->waypoints._buffer[w].cluster_id == reports[i].cluster_id;
          all = found;
        }
        if (all && !covered && matched)
          printf("covering plan %.3f s after the first report since the match\n",
                 (dds_time() - first_report_after_match) / 1e9);
        covered |= all;
      }
      dds_return_loan(reader, samples, n);
      samples[0] = NULL;
    }
    fflush(stdout);
  }
  /* Phase 2: ~/replan, every ROUND until answered, for at least REPLAN_TIME (also when no plan
   * came: a refused peer's calls must go unanswered too). Requests written before the node's
   * request reader matched are lost, hence the rounds. */
  if (deadline < dds_time() + REPLAN_TIME)
    deadline = dds_time() + REPLAN_TIME;
  int answered = 0;
  while (!answered && dds_time() < deadline) {
    std_srvs_srv_dds__Trigger_Request_ request = {0};
    dds_write(requests, &request);
    dds_sleepfor(ROUND);
    void *samples[1] = {NULL};
    dds_sample_info_t info[1];
    dds_return_t n;
    while ((n = dds_take(replies, samples, info, 1, 1)) > 0) {
      const std_srvs_srv_dds__Trigger_Response_ *reply = samples[0];
      if (info[0].valid_data) {
        printf("replan: %s %s\n", reply->success ? "true" : "false", reply->message);
        answered = 1;
      }
      dds_return_loan(replies, samples, n);
      samples[0] = NULL;
    }
  }
  dds_delete(participant);
  printf("peer: %s; %s\n", covered ? "a plan covers the reports" : "no plan",
         answered ? "replan answered" : "no reply to replan");
  return covered ? (answered ? 0 : 3) : 1;
}
