/* An operator on Eclipse Cyclone DDS (C API): reports the clusters of an instance on
 * rt/<ns>/cluster_reports until a plan on rt/<ns>/plan covers them, then exits 0; exits 1 when
 * none came within the time given. Security, interfaces and the rest come from CYCLONEDDS_URI,
 * as for any Cyclone DDS program, so the same binary is a secured or an unsecured peer.
 *
 * Usage: cyclone_peer NAMESPACE FRAME_ID SECONDS CLUSTERS_FILE
 *   CLUSTERS_FILE: one "id x y node_count" line per cluster.
 * Prints "plan SEQ: N waypoints" for each plan received. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "ros_types.h"

#define MAX_CLUSTERS 1000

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

  dds_time_t deadline = dds_time() + (dds_duration_t)(seconds * 1e9);
  int covered = 0;
  while (!covered && dds_time() < deadline) {
    for (int i = 0; i < count; i++)
      dds_write(writer, &reports[i]);
    dds_sleepfor(DDS_MSECS(500));
    void *samples[1] = {NULL};
    dds_sample_info_t info[1];
    dds_return_t n;
    while ((n = dds_take(reader, samples, info, 1, 1)) > 0) {
      const uav_aoi_planner_msg_dds__Plan_ *plan = samples[0];
      if (!info[0].valid_data)
        continue;
      printf("plan %u: %u waypoints\n", plan->plan_seq, plan->waypoints._length);
      fflush(stdout);
      int all = (int)plan->waypoints._length == count;
      for (int i = 0; all && i < count; i++) {
        int found = 0;
        for (uint32_t w = 0; w < plan->waypoints._length; w++)
          found |= plan->waypoints._buffer[w].cluster_id == reports[i].cluster_id;
        all = found;
      }
      covered |= all;
      dds_return_loan(reader, samples, n);
      samples[0] = NULL;
    }
  }
  dds_delete(participant);
  printf(covered ? "peer: a plan covers the reports\n" : "peer: no plan\n");
  return covered ? 0 : 1;
}
