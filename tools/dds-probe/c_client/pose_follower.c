/* A headless third-party client: plain C, Cyclone DDS, types generated from
 * idl/ by `idlc -l c`. It follows RigPose samples and checks them against the
 * values the omnislam publisher is known to send (tools/dds-probe/samples.hpp:
 * make_sample<RigPose>(k)), so every field is decoded by Cyclone's own
 * generated deserialiser, independently of omnislam's C++ classes.
 *
 * usage: pose_follower TOPIC COUNT TIMEOUT_S [--print]   (CYCLONEDDS_URI selects the network)
 * exit 0 when COUNT poses arrived in order with the expected values.
 *
 * --print: follow a running system instead (reliable, volatile, as the pose
 * optimiser publishes): print one line per pose,
 *   frame_seq exposure_ns state tx ty tz qx qy qz qw num_inliers
 * with every double in %.17g (exact), and exit 0 after COUNT poses. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "omnislam/state.h"

static int close_to(double a, double b) { return fabs(a - b) <= 1e-12 * (1.0 + fabs(b)); }

int main(int argc, char** argv) {
  if (argc != 4 && !(argc == 5 && strcmp(argv[4], "--print") == 0)) {
    fprintf(stderr, "usage: %s TOPIC COUNT TIMEOUT_S [--print]\n", argv[0]);
    return 2;
  }
  const int print = argc == 5;
  const char* topic_name = argv[1];
  const int count = atoi(argv[2]);
  const double timeout_s = atof(argv[3]);
  const char* domain_env = getenv("OMNISLAM_DOMAIN_ID");
  const dds_domainid_t domain = domain_env ? (dds_domainid_t)atoi(domain_env) : 0;

  dds_entity_t participant = dds_create_participant(domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(participant));
    return 2;
  }
  dds_entity_t topic =
      dds_create_topic(participant, &omnislam_msg_RigPose_desc, topic_name, NULL, NULL);
  if (topic < 0) {
    fprintf(stderr, "dds_create_topic: %s\n", dds_strretcode(topic));
    return 2;
  }
  /* QoS set explicitly (vendor defaults differ): reliable, transient local. */
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, print ? DDS_DURABILITY_VOLATILE : DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, count);
  dds_entity_t reader = dds_create_reader(participant, topic, qos, NULL);
  dds_delete_qos(qos);
  if (reader < 0) {
    fprintf(stderr, "dds_create_reader: %s\n", dds_strretcode(reader));
    return 2;
  }

  int received = 0, wrong = 0;
  const dds_time_t end = dds_time() + (dds_time_t)(timeout_s * 1e9);
  while (received + wrong < count && dds_time() < end) {
    void* samples[1] = {NULL};
    dds_sample_info_t info[1];
    const dds_return_t n = dds_take(reader, samples, info, 1, 1);
    if (n <= 0) {
      dds_sleepfor(DDS_MSECS(10));
      continue;
    }
    if (info[0].valid_data) {
      const omnislam_msg_RigPose* p = (const omnislam_msg_RigPose*)samples[0];
      const unsigned long long k = (unsigned long long)received + (unsigned long long)wrong;
      if (print) {
        const omnislam_msg_Transform* t = &p->T_world_rig;
        printf("%llu %lld %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %u\n", (unsigned long long)p->trace.frame_seq,
               (long long)p->trace.exposure_ns, (int)p->state, t->translation.x, t->translation.y, t->translation.z,
               t->rotation.x, t->rotation.y, t->rotation.z, t->rotation.w, (unsigned)p->num_inliers);
        fflush(stdout);
        ++received;
        dds_return_loan(reader, samples, n);
        continue;
      }
      const int ok = p->trace.frame_seq == k &&
                     close_to(p->T_world_rig.translation.x, 0.5 * (double)k) &&
                     close_to(p->T_world_rig.translation.y, -1.25 - (double)k) &&
                     close_to(p->T_world_rig.translation.z, 3.0 + 1e-3 * (double)k) &&
                     close_to(p->T_world_rig.rotation.y, 0.6) &&
                     close_to(p->T_world_rig.rotation.w, 0.8) &&
                     close_to(p->covariance[0], 1e-4 * (double)(k + 1)) &&
                     close_to(p->covariance[1], 1e-6) &&
                     p->state == omnislam_msg_TRACKING_METRIC && p->num_observations == 600 &&
                     p->is_keyframe == (k % 5 == 0) && p->trace.stages._length == 3 &&
                     strcmp(p->trace.stages._buffer[2].stage, "stage2") == 0;
      if (ok) {
        ++received;
      } else {
        ++wrong;
        fprintf(stderr, "pose %llu: unexpected values (frame_seq %llu, x %.17g)\n", k,
                (unsigned long long)p->trace.frame_seq, p->T_world_rig.translation.x);
      }
    }
    dds_return_loan(reader, samples, n);
  }
  if (print) {
    fprintf(stderr, "pose_follower: %d/%d poses\n", received, count);
    dds_delete(participant);
    return received == count ? 0 : 1;
  }
  printf("pose_follower: %d/%d poses as expected, %d wrong\n", received, count, wrong);
  dds_delete(participant);
  return (received == count && wrong == 0) ? 0 : 1;
}
