#include "io/net/messages.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "io/net/frame.h"

namespace roomex::io {
namespace {

using nlohmann::json;

// The bits of a float or double as the same-sized integer, and back.
template <typename To, typename From>
To BitCast(From v) {
  static_assert(sizeof(To) == sizeof(From));
  To out;
  std::memcpy(&out, &v, sizeof out);
  return out;
}

// Invalid UTF-8 in a text field is replaced rather than thrown on.
std::string Dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

PayloadStatus Invalid(const std::string& message, std::string* error) {
  if (error) *error = message;
  return PayloadStatus::kInvalid;
}

// Parses a JSON object; on failure sets `error` naming `what`.
bool ParseObject(std::string_view payload, const char* what, json* out, std::string* error) {
  *out = json::parse(payload.begin(), payload.end(), nullptr, /*allow_exceptions=*/false);
  if (out->is_discarded() || !out->is_object()) {
    if (error) *error = std::string(what) + " payload is not a JSON object";
    return false;
  }
  return true;
}

// Reads a required field of type T; false with a message naming the field otherwise.
template <typename T>
bool Field(const json& j, const char* what, const char* key, T* out, std::string* error) {
  const auto it = j.find(key);
  bool ok = it != j.end();
  if (ok) {
    if constexpr (std::is_same_v<T, std::string>) {
      ok = it->is_string();
    } else if constexpr (std::is_integral_v<T>) {
      ok = it->is_number_integer() &&
           (it->is_number_unsigned()
                ? it->template get<uint64_t>() <= uint64_t{std::numeric_limits<T>::max()}
                : it->template get<int64_t>() >= std::numeric_limits<T>::min() &&
                      it->template get<int64_t>() <= std::numeric_limits<T>::max());
    } else {
      ok = it->is_number();
    }
  }
  if (!ok) {
    if (error) *error = std::string(what) + "." + key + ": missing or of the wrong type";
    return false;
  }
  *out = it->template get<T>();
  return true;
}

// Reads a required array of 32-bit integers.
bool IntArray(const json& j, const char* what, const char* key, std::vector<int>* out,
              std::string* error) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array()) {
    if (error) *error = std::string(what) + "." + key + ": missing or not an array";
    return false;
  }
  for (const json& r : *it) {
    if (!r.is_number_integer() || r.get<double>() < std::numeric_limits<int>::min() ||
        r.get<double>() > std::numeric_limits<int>::max()) {
      if (error) *error = std::string(what) + "." + key + ": not all 32-bit integers";
      return false;
    }
    out->push_back(r.get<int>());
  }
  return true;
}

// Reads a required field that may be null (then `out` is reset).
template <typename T>
bool NullableField(const json& j, const char* what, const char* key, std::optional<T>* out,
                   std::string* error) {
  const auto it = j.find(key);
  if (it != j.end() && it->is_null()) {
    out->reset();
    return true;
  }
  T v{};
  if (!Field(j, what, key, &v, error)) return false;
  *out = v;
  return true;
}

}  // namespace

std::string EncodeScan(const Scan& scan) {
  const std::size_t n = scan.points_sensor ? scan.points_sensor->size() : 0;
  if (n > (std::numeric_limits<uint32_t>::max() - kScanPayloadHeaderBytes) / 12) {
    throw std::invalid_argument("scan " + std::to_string(scan.id) + ": " + std::to_string(n) +
                                " points do not fit one message");
  }
  std::string out;
  out.reserve(kScanPayloadHeaderBytes + 12 * n);
  AppendLe64(static_cast<uint64_t>(static_cast<int64_t>(scan.id)), &out);
  AppendLe64(BitCast<uint64_t>(scan.stamp_s), &out);
  const Eigen::Matrix4d m = scan.T_world_sensor.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) AppendLe64(BitCast<uint64_t>(m(r, c)), &out);
  AppendLe32(static_cast<uint32_t>(n), &out);
  for (std::size_t i = 0; i < n; ++i) {
    const pcl::PointXYZ& p = (*scan.points_sensor)[i];
    for (const float v : {p.x, p.y, p.z}) AppendLe32(BitCast<uint32_t>(v), &out);
  }
  return out;
}

PayloadStatus DecodeScan(std::string_view payload, Scan* out, std::string* error) {
  if (payload.size() < kScanPayloadHeaderBytes) {
    return Invalid("scan payload of " + std::to_string(payload.size()) +
                       " bytes is shorter than its " + std::to_string(kScanPayloadHeaderBytes) +
                       "-byte header",
                   error);
  }
  const char* p = payload.data();
  const int64_t id = static_cast<int64_t>(LoadLe64(p));
  const std::string name = "scan " + std::to_string(id);
  if (id < std::numeric_limits<int>::min() || id > std::numeric_limits<int>::max()) {
    return Invalid(name + ": id does not fit a 32-bit int", error);
  }
  const double stamp_s = BitCast<double>(LoadLe64(p + 8));
  if (!std::isfinite(stamp_s)) return Invalid(name + ": stamp_s is not finite", error);
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = BitCast<double>(LoadLe64(p + 16 + 8 * (4 * r + c)));
  if (!m.allFinite()) return Invalid(name + ": T_world_sensor is not finite", error);
  if (m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) {
    return Invalid(name + ": T_world_sensor bottom row is not 0 0 0 1", error);
  }
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  const double orth_err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth_err > 1e-6 || R.determinant() < 0.0) {
    return Invalid(name + ": T_world_sensor rotation is not orthonormal (error " +
                       std::to_string(orth_err) + ", det " + std::to_string(R.determinant()) + ")",
                   error);
  }
  const uint64_t n = LoadLe32(p + 144);
  const uint64_t expected = kScanPayloadHeaderBytes + 12 * n;
  if (payload.size() != expected) {
    return Invalid(name + ": " + std::to_string(n) + " points need " + std::to_string(expected) +
                       " payload bytes, got " + std::to_string(payload.size()),
                   error);
  }
  out->id = static_cast<int>(id);
  out->stamp_s = stamp_s;
  out->T_world_sensor.matrix() = m;
  out->points_sensor.reset(new Cloud);
  Cloud& cloud = *out->points_sensor;
  cloud.resize(n);
  const char* q = p + kScanPayloadHeaderBytes;
  for (uint64_t i = 0; i < n; ++i, q += 12) {
    cloud[i] = pcl::PointXYZ(BitCast<float>(LoadLe32(q)), BitCast<float>(LoadLe32(q + 4)),
                             BitCast<float>(LoadLe32(q + 8)));
  }
  cloud.width = static_cast<uint32_t>(n);
  cloud.height = 1;
  cloud.is_dense = false;
  return PayloadStatus::kOk;
}

const char* ToString(AckMessage::Status s) {
  return s == AckMessage::Status::kAccepted ? "accepted" : "refused";
}

std::string EncodeAck(const AckMessage& ack) {
  return Dump({{"scan", ack.scan_id}, {"status", ToString(ack.status)}, {"reason", ack.reason}});
}

PayloadStatus DecodeAck(std::string_view payload, AckMessage* out, std::string* error) {
  json j;
  std::string status;
  AckMessage ack;
  if (!ParseObject(payload, "ack", &j, error) || !Field(j, "ack", "scan", &ack.scan_id, error) ||
      !Field(j, "ack", "status", &status, error) ||
      !Field(j, "ack", "reason", &ack.reason, error)) {
    return PayloadStatus::kInvalid;
  }
  if (status == "accepted") {
    ack.status = AckMessage::Status::kAccepted;
  } else if (status == "refused") {
    ack.status = AckMessage::Status::kRefused;
  } else {
    return Invalid("ack.status: \"" + status + "\" is neither accepted nor refused", error);
  }
  *out = ack;
  return PayloadStatus::kOk;
}

std::string EncodeDecision(const DecisionMessage& d) {
  json j{{"scan", d.scan_id},
         {"decision", d.decision},
         {"mode", d.mode},
         {"planner", d.planner},
         {"goal", nullptr},
         {"room", d.room},
         {"rooms_detected", d.rooms_detected},
         {"rooms_done", d.rooms_done},
         {"explored_area_m2", d.explored_area_m2},
         {"note", d.note}};
  if (d.has_goal)
    j["goal"] = {{"x_m", d.goal_x_m}, {"y_m", d.goal_y_m}, {"yaw_rad", d.goal_yaw_rad}};
  return Dump(j);
}

PayloadStatus DecodeDecision(std::string_view payload, DecisionMessage* out, std::string* error) {
  json j;
  DecisionMessage d;
  if (!ParseObject(payload, "decision", &j, error) ||
      !Field(j, "decision", "scan", &d.scan_id, error) ||
      !Field(j, "decision", "decision", &d.decision, error) ||
      !Field(j, "decision", "mode", &d.mode, error) ||
      !Field(j, "decision", "planner", &d.planner, error) ||
      !Field(j, "decision", "room", &d.room, error) ||
      !Field(j, "decision", "explored_area_m2", &d.explored_area_m2, error) ||
      !Field(j, "decision", "note", &d.note, error)) {
    return PayloadStatus::kInvalid;
  }
  const auto goal = j.find("goal");
  if (goal == j.end()) return Invalid("decision.goal: missing (null when there is none)", error);
  if (goal->is_object()) {
    if (!Field(*goal, "decision.goal", "x_m", &d.goal_x_m, error) ||
        !Field(*goal, "decision.goal", "y_m", &d.goal_y_m, error) ||
        !Field(*goal, "decision.goal", "yaw_rad", &d.goal_yaw_rad, error)) {
      return PayloadStatus::kInvalid;
    }
    d.has_goal = true;
  } else if (!goal->is_null()) {
    return Invalid("decision.goal: neither an object nor null", error);
  }
  if (!IntArray(j, "decision", "rooms_detected", &d.rooms_detected, error) ||
      !IntArray(j, "decision", "rooms_done", &d.rooms_done, error)) {
    return PayloadStatus::kInvalid;
  }
  *out = d;
  return PayloadStatus::kOk;
}

DecisionMessage ToMessage(const Decision& d) {
  DecisionMessage m;
  m.scan_id = d.scan_id;
  m.decision = ToString(d.kind);
  m.mode = ToString(d.mode);
  m.planner = ToString(d.planner);
  m.has_goal = d.kind == Decision::Kind::kGoal;
  if (m.has_goal) {
    m.goal_x_m = d.goal.x_m;
    m.goal_y_m = d.goal.y_m;
    m.goal_yaw_rad = d.goal.yaw_rad;
  }
  m.room = d.room;
  for (const Room& r : d.new_rooms) m.rooms_detected.push_back(r.id);
  m.rooms_done = d.rooms_done;
  m.explored_area_m2 = d.explored_area_m2;
  m.note = d.note;
  return m;
}

std::string EncodePose(const PoseMessage& p) {
  return Dump({{"x_m", p.x_m}, {"y_m", p.y_m}, {"z_m", p.z_m}, {"yaw_rad", p.yaw_rad}});
}

PayloadStatus DecodePose(std::string_view payload, PoseMessage* out, std::string* error) {
  json j;
  PoseMessage p;
  if (!ParseObject(payload, "pose", &j, error) || !Field(j, "pose", "x_m", &p.x_m, error) ||
      !Field(j, "pose", "y_m", &p.y_m, error) || !Field(j, "pose", "z_m", &p.z_m, error) ||
      !Field(j, "pose", "yaw_rad", &p.yaw_rad, error)) {
    return PayloadStatus::kInvalid;
  }
  // JSON has no NaN or infinity, but a number can still overflow a double.
  for (const double v : {p.x_m, p.y_m, p.z_m, p.yaw_rad})
    if (!std::isfinite(v)) return Invalid("pose: not all values are finite", error);
  *out = p;
  return PayloadStatus::kOk;
}

Eigen::Isometry3d ToTransform(const PoseMessage& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(p.x_m, p.y_m, p.z_m));
  T.rotate(Eigen::AngleAxisd(p.yaw_rad, Eigen::Vector3d::UnitZ()));
  return T;
}

std::string EncodeHello(const HelloMessage& h) {
  const auto or_null = [](const auto& v) { return v ? json(*v) : json(nullptr); };
  return Dump({{"server", h.server},
               {"protocol", h.protocol},
               {"mode", h.mode},
               {"scans", h.scans},
               {"last_scan_id", or_null(h.last_scan_id)},
               {"last_stamp_s", or_null(h.last_stamp_s)},
               {"resumed_scans", h.resumed_scans},
               {"resumed_last_scan_id", or_null(h.resumed_last_scan_id)},
               {"exploration_done", h.exploration_done},
               {"max_queue", h.max_queue},
               {"heartbeat_interval_s", h.heartbeat_interval_s},
               {"idle_timeout_s", h.idle_timeout_s},
               {"max_message_bytes", h.max_message_bytes}});
}

PayloadStatus DecodeHello(std::string_view payload, HelloMessage* out, std::string* error) {
  json j;
  HelloMessage h;
  if (!ParseObject(payload, "hello", &j, error) ||
      !Field(j, "hello", "server", &h.server, error) ||
      !Field(j, "hello", "protocol", &h.protocol, error) ||
      !Field(j, "hello", "mode", &h.mode, error) || !Field(j, "hello", "scans", &h.scans, error) ||
      !NullableField(j, "hello", "last_scan_id", &h.last_scan_id, error) ||
      !NullableField(j, "hello", "last_stamp_s", &h.last_stamp_s, error) ||
      !Field(j, "hello", "resumed_scans", &h.resumed_scans, error) ||
      !NullableField(j, "hello", "resumed_last_scan_id", &h.resumed_last_scan_id, error) ||
      !Field(j, "hello", "max_queue", &h.max_queue, error) ||
      !Field(j, "hello", "heartbeat_interval_s", &h.heartbeat_interval_s, error) ||
      !Field(j, "hello", "idle_timeout_s", &h.idle_timeout_s, error) ||
      !Field(j, "hello", "max_message_bytes", &h.max_message_bytes, error)) {
    return PayloadStatus::kInvalid;
  }
  const auto done = j.find("exploration_done");
  if (done == j.end() || !done->is_boolean())
    return Invalid("hello.exploration_done: missing or not a boolean", error);
  h.exploration_done = done->get<bool>();
  *out = h;
  return PayloadStatus::kOk;
}

}  // namespace roomex::io
