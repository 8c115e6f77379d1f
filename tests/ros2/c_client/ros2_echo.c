/* A plain C subscriber of ROS 2 types, as a third-party tool would write it:
 * Cyclone DDS's C API and the types idlc generates from idl/ros2/ (so every
 * field is decoded by Cyclone's own generated code, independently of
 * omnislam's C++ classes), reader QoS as a ROS 2 node's (reliable, volatile).
 * Used by tests/ros2/test_ros2_bridge.cpp against omnislam-ros2-bridge.
 *
 * usage: ros2_echo odom|tf DDS_TOPIC TIMEOUT_S DOMAIN   (CYCLONEDDS_URI selects
 * the network). Prints "ready" once its reader
 * exists, then one line per sample until TIMEOUT_S (every double %.17g: exact):
 *   odom: odom SEC NANOSEC FRAME CHILD PX PY PZ QX QY QZ QW C0..C35 T0..T35
 *   tf:   tf N then per transform SEC NANOSEC PARENT CHILD TX TY TZ QX QY QZ QW
 * Exits 0 at the timeout, 2 on a DDS error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "ros2/nav_msgs.h"
#include "ros2/tf2_msgs.h"

static void print_odom(const nav_msgs_msg_dds__Odometry_* o) {
  const geometry_msgs_msg_dds__Pose_* p = &o->pose.pose;
  printf("odom %d %u %s %s %.17g %.17g %.17g %.17g %.17g %.17g %.17g", (int)o->header.stamp.sec,
         (unsigned)o->header.stamp.nanosec, o->header.frame_id, o->child_frame_id, p->position.x, p->position.y,
         p->position.z, p->orientation.x, p->orientation.y, p->orientation.z, p->orientation.w);
  for (int i = 0; i < 36; ++i) printf(" %.17g", o->pose.covariance[i]);
  for (int i = 0; i < 36; ++i) printf(" %.17g", o->twist.covariance[i]);
  printf("\n");
}

static void print_tf(const tf2_msgs_msg_dds__TFMessage_* m) {
  printf("tf %u", (unsigned)m->transforms._length);
  for (uint32_t i = 0; i < m->transforms._length; ++i) {
    const geometry_msgs_msg_dds__TransformStamped_* t = &m->transforms._buffer[i];
    const geometry_msgs_msg_dds__Transform_* x = &t->transform;
    printf(" %d %u %s %s %.17g %.17g %.17g %.17g %.17g %.17g %.17g", (int)t->header.stamp.sec,
           (unsigned)t->header.stamp.nanosec, t->header.frame_id, t->child_frame_id, x->translation.x,
           x->translation.y, x->translation.z, x->rotation.x, x->rotation.y, x->rotation.z, x->rotation.w);
  }
  printf("\n");
}

int main(int argc, char** argv) {
  if (argc != 5 || (strcmp(argv[1], "odom") != 0 && strcmp(argv[1], "tf") != 0)) {
    fprintf(stderr, "usage: %s odom|tf DDS_TOPIC TIMEOUT_S DOMAIN\n", argv[0]);
    return 2;
  }
  const int odom = strcmp(argv[1], "odom") == 0;
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[4]);
  dds_entity_t participant = dds_create_participant(domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(participant));
    return 2;
  }
  dds_entity_t topic = dds_create_topic(
      participant, odom ? &nav_msgs_msg_dds__Odometry__desc : &tf2_msgs_msg_dds__TFMessage__desc, argv[2], NULL, NULL);
  if (topic < 0) {
    fprintf(stderr, "dds_create_topic: %s\n", dds_strretcode(topic));
    return 2;
  }
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 100);
  dds_entity_t reader = dds_create_reader(participant, topic, qos, NULL);
  dds_delete_qos(qos);
  if (reader < 0) {
    fprintf(stderr, "dds_create_reader: %s\n", dds_strretcode(reader));
    return 2;
  }
  printf("ready\n");
  fflush(stdout);
  const dds_time_t end = dds_time() + (dds_time_t)(atof(argv[3]) * 1e9);
  while (dds_time() < end) {
    void* samples[1] = {NULL};
    dds_sample_info_t info[1];
    const dds_return_t n = dds_take(reader, samples, info, 1, 1);
    if (n <= 0) {
      dds_sleepfor(DDS_MSECS(5));
      continue;
    }
    if (info[0].valid_data) {
      if (odom) print_odom((const nav_msgs_msg_dds__Odometry_*)samples[0]);
      else print_tf((const tf2_msgs_msg_dds__TFMessage_*)samples[0]);
      fflush(stdout);
    }
    dds_return_loan(reader, samples, n);
  }
  dds_delete(participant);
  return 0;
}
