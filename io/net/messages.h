// Payloads of the online protocol's messages (the framing is io/frame.h).
//
// scan (MessageType::kScan), binary, little-endian:
//   offset size      field
//        0    8      id, i64 (must fit a 32-bit int)
//        8    8      stamp_s, f64 (finite)
//       16  128      T_world_sensor, 16 f64, row-major 4x4 (rigid: bottom row 0 0 0 1,
//                    orthonormal rotation with determinant +1)
//      144    4      N, u32 point count
//      148  12 N     points in the sensor frame, metres, float32 x y z each
//   The payload is exactly 148 + 12 N bytes. NaN / infinite points pass through (the
//   slice stage drops and counts them).
// ack (kAck), decision (kDecision), pose (kPose), the server's hello (kHello): one JSON
// object each, UTF-8 (fields below). A client's hello, error (kError): UTF-8 text.
// heartbeat, bye: empty.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pipeline/explorer.h"
#include "stages/types.h"

namespace roomex::io {

// Result of decoding a payload: refused input is kInvalid with a message, never a crash.
enum class PayloadStatus { kOk, kInvalid };

inline constexpr std::size_t kScanPayloadHeaderBytes = 148;

std::string EncodeScan(const Scan& scan);
// Fills `out` (a new cloud) from `payload`; on kInvalid `error` says which field and why.
PayloadStatus DecodeScan(std::string_view payload, Scan* out, std::string* error);

// The server's answer to one scan, sent once the scan is journaled (accepted) or refused.
struct AckMessage {
  enum class Status { kAccepted, kRefused };
  int scan_id = 0;
  Status status = Status::kAccepted;
  std::string reason;  // why a scan was refused (e.g. "duplicate scan id 4"), else empty
};
const char* ToString(AckMessage::Status s);
// {"scan": 3, "status": "accepted"|"refused", "reason": "..."}
std::string EncodeAck(const AckMessage& ack);
PayloadStatus DecodeAck(std::string_view payload, AckMessage* out, std::string* error);

// What the pipeline decided after one scan.
struct DecisionMessage {
  int scan_id = 0;
  std::string decision = "exploration_done";  // ToString(Decision::Kind): goal, exploration_done
  std::string mode = "2d";                    // ToString(ExploreMode)
  std::string planner = "2d";                 // ToString(Decision::Planner): 2d or 3d
  bool has_goal = false;                      // goal_* below are valid
  double goal_x_m = 0.0;                      // world frame
  double goal_y_m = 0.0;                      // world frame
  double goal_yaw_rad = 0.0;                  // world frame, about z
  int room = -1;                              // the room being explored in 3D, or -1
  std::vector<int> rooms_detected;            // ids of rooms detected with this scan
  std::vector<int> rooms_done;                // ids of rooms finished with this scan
  double explored_area_m2 = 0.0;              // of the exploration polygon
  std::string note;                           // why, in words
};
// {"scan":, "decision":, "mode":, "planner":, "goal": {"x_m":, "y_m":, "yaw_rad":} or null,
//  "room":, "rooms_detected": [ids], "rooms_done": [ids], "explored_area_m2":, "note":}
std::string EncodeDecision(const DecisionMessage& d);
PayloadStatus DecodeDecision(std::string_view payload, DecisionMessage* out, std::string* error);
// The wire form of a pipeline decision.
DecisionMessage ToMessage(const Decision& d);

// The pose of the robot's Velodyne for the next scan it assembles (`roomex serve
// --velodyne-port`): the sensor frame of io/velodyne.h in the world, z up.
struct PoseMessage {
  double x_m = 0.0;      // world frame
  double y_m = 0.0;      // world frame
  double z_m = 0.0;      // world frame, the sensor's height above the floor
  double yaw_rad = 0.0;  // rotation of the sensor frame about the world z axis
};
// {"x_m":, "y_m":, "z_m":, "yaw_rad":}, all finite.
std::string EncodePose(const PoseMessage& p);
PayloadStatus DecodePose(std::string_view payload, PoseMessage* out, std::string* error);
// The rigid transform world <- sensor of `p`.
Eigen::Isometry3d ToTransform(const PoseMessage& p);

// What the server sends first on every connection: the state of the session, so that a
// driver that reconnects (or finds a restarted server) knows which scans it already has.
struct HelloMessage {
  std::string server = "roomex serve";
  int protocol = 1;                          // kFrameVersion
  std::string mode = "rooms";                // ToString(ExploreMode)
  int scans = 0;                             // accepted so far, resumed ones included
  std::optional<int> last_scan_id;           // of the last accepted scan
  std::optional<double> last_stamp_s;        // of the last accepted scan
  int resumed_scans = 0;                     // replayed from the journal at start-up
  std::optional<int> resumed_last_scan_id;   // the last of those: its decision, and those
                                             // of the scans before it, are not sent again
  bool exploration_done = false;             // the last decision was exploration_done
  int max_queue = 0;                         // scans accepted but not yet processed, at most
  double heartbeat_interval_s = 0.0;         // s; the server sends heartbeats this often
  double idle_timeout_s = 0.0;               // s; a silent client is disconnected after this
  uint32_t max_message_bytes = 0;            // bytes of payload; larger frames are refused
};
// {"server":, "protocol":, "mode":, "scans":, "last_scan_id": n|null, "last_stamp_s": x|null,
//  "resumed_scans":, "resumed_last_scan_id": n|null, "exploration_done":, "max_queue":,
//  "heartbeat_interval_s":, "idle_timeout_s":, "max_message_bytes":}
std::string EncodeHello(const HelloMessage& h);
PayloadStatus DecodeHello(std::string_view payload, HelloMessage* out, std::string* error);

}  // namespace roomex::io
