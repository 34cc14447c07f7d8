#include "io/net/messages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "io/net/frame.h"
#include "tests/io/formats/test_scans.h"

namespace roomex::io {
namespace {

TEST(ScanMessageTest, RoundTripsBitExactly) {
  const Scan s = MakeTestScan(7, 1000);
  const std::string payload = EncodeScan(s);
  EXPECT_EQ(payload.size(), kScanPayloadHeaderBytes + 12 * 1000);
  Scan back;
  std::string error;
  ASSERT_EQ(DecodeScan(payload, &back, &error), PayloadStatus::kOk) << error;
  ExpectSameScan(s, back);
}

TEST(ScanMessageTest, EmptyScanAndNonFinitePointsPassThrough) {
  Scan s = MakeTestScan(1, 0);
  Scan back;
  std::string error;
  ASSERT_EQ(DecodeScan(EncodeScan(s), &back, &error), PayloadStatus::kOk) << error;
  EXPECT_TRUE(back.points_sensor->empty());
  s.points_sensor->push_back(pcl::PointXYZ(std::numeric_limits<float>::quiet_NaN(), 1, 2));
  s.points_sensor->push_back(pcl::PointXYZ(std::numeric_limits<float>::infinity(), 1, 2));
  ASSERT_EQ(DecodeScan(EncodeScan(s), &back, &error), PayloadStatus::kOk) << error;
  ASSERT_EQ(back.points_sensor->size(), 2u);
  EXPECT_TRUE(std::isnan((*back.points_sensor)[0].x));
  EXPECT_TRUE(std::isinf((*back.points_sensor)[1].x));
}

TEST(ScanMessageTest, RefusesAPointCountThatDisagreesWithTheSize) {
  std::string payload = EncodeScan(MakeTestScan(3, 10));
  Scan back;
  std::string error;
  EXPECT_EQ(DecodeScan(std::string_view(payload).substr(0, payload.size() - 1), &back, &error),
            PayloadStatus::kInvalid);
  EXPECT_NE(error.find("scan 3: 10 points need 268 payload bytes, got 267"), std::string::npos)
      << error;
  // A count of 4 billion in a small payload: refused by arithmetic, nothing allocated.
  payload[144] = payload[145] = payload[146] = payload[147] = static_cast<char>(0xFF);
  EXPECT_EQ(DecodeScan(payload, &back, &error), PayloadStatus::kInvalid);
  EXPECT_NE(error.find("4294967295 points"), std::string::npos) << error;
  EXPECT_EQ(DecodeScan("short", &back, &error), PayloadStatus::kInvalid);
  EXPECT_NE(error.find("shorter than its 148-byte header"), std::string::npos) << error;
}

TEST(ScanMessageTest, RefusesANonRigidOrNonFinitePose) {
  Scan s = MakeTestScan(4, 5);
  Scan back;
  std::string error;
  s.T_world_sensor.matrix()(0, 0) *= 1.01;
  EXPECT_EQ(DecodeScan(EncodeScan(s), &back, &error), PayloadStatus::kInvalid);
  EXPECT_NE(error.find("scan 4: T_world_sensor rotation is not orthonormal"), std::string::npos)
      << error;
  s = MakeTestScan(4, 5);
  s.T_world_sensor.matrix().col(0) *= -1.0;  // a reflection: orthonormal, det -1
  EXPECT_EQ(DecodeScan(EncodeScan(s), &back, &error), PayloadStatus::kInvalid);
  s = MakeTestScan(4, 5);
  s.T_world_sensor.matrix()(1, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(DecodeScan(EncodeScan(s), &back, &error), PayloadStatus::kInvalid);
  EXPECT_NE(error.find("not finite"), std::string::npos) << error;
  s = MakeTestScan(4, 5);
  s.T_world_sensor.matrix()(3, 0) = 0.5;
  EXPECT_EQ(DecodeScan(EncodeScan(s), &back, &error), PayloadStatus::kInvalid);
  EXPECT_NE(error.find("bottom row"), std::string::npos) << error;
  s = MakeTestScan(4, 5);
  s.stamp_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(DecodeScan(EncodeScan(s), &back, &error), PayloadStatus::kInvalid);
  EXPECT_NE(error.find("stamp_s"), std::string::npos) << error;
}

TEST(AckMessageTest, RoundTripsAndRefusesBadJson) {
  AckMessage a;
  a.scan_id = 12;
  a.status = AckMessage::Status::kRefused;
  a.reason = "duplicate scan id 12";
  AckMessage back;
  std::string error;
  ASSERT_EQ(DecodeAck(EncodeAck(a), &back, &error), PayloadStatus::kOk) << error;
  EXPECT_EQ(back.scan_id, 12);
  EXPECT_EQ(back.status, AckMessage::Status::kRefused);
  EXPECT_EQ(back.reason, a.reason);
  EXPECT_EQ(DecodeAck("{not json", &back, &error), PayloadStatus::kInvalid);
  EXPECT_EQ(DecodeAck(R"({"scan": 1, "status": "maybe", "reason": ""})", &back, &error),
            PayloadStatus::kInvalid);
  EXPECT_NE(error.find("ack.status"), std::string::npos) << error;
  EXPECT_EQ(
      DecodeAck(R"({"scan": 99999999999, "status": "accepted", "reason": ""})", &back, &error),
      PayloadStatus::kInvalid);
  EXPECT_NE(error.find("ack.scan"), std::string::npos) << error;
}

TEST(DecisionMessageTest, RoundTripsWithAndWithoutAGoal) {
  DecisionMessage d;
  d.scan_id = 5;
  d.decision = "goal";
  d.mode = "rooms";
  d.has_goal = true;
  d.goal_x_m = 3.25;
  d.goal_y_m = -1.5;
  d.goal_yaw_rad = 0.75;
  d.planner = "3d";
  d.room = 2;
  d.rooms_detected = {3};
  d.rooms_done = {0, 2};
  d.explored_area_m2 = 48.5;
  d.note = "invalid utf-8 \xff is replaced, not thrown";
  DecisionMessage back;
  std::string error;
  ASSERT_EQ(DecodeDecision(EncodeDecision(d), &back, &error), PayloadStatus::kOk) << error;
  EXPECT_TRUE(back.has_goal);
  EXPECT_EQ(back.goal_x_m, 3.25);
  EXPECT_EQ(back.goal_y_m, -1.5);
  EXPECT_EQ(back.goal_yaw_rad, 0.75);
  EXPECT_EQ(back.rooms_done, (std::vector<int>{0, 2}));
  EXPECT_EQ(back.rooms_detected, std::vector<int>{3});
  EXPECT_EQ(back.mode, "rooms");
  EXPECT_EQ(back.planner, "3d");
  EXPECT_EQ(back.room, 2);

  d.has_goal = false;
  d.decision = "exploration_done";
  ASSERT_EQ(DecodeDecision(EncodeDecision(d), &back, &error), PayloadStatus::kOk) << error;
  EXPECT_FALSE(back.has_goal);
  EXPECT_EQ(back.decision, "exploration_done");
  EXPECT_EQ(DecodeDecision(R"({"scan": 1})", &back, &error), PayloadStatus::kInvalid);
  EXPECT_NE(error.find("decision.decision"), std::string::npos) << error;
}

TEST(DecisionMessageTest, ToMessageCarriesTheGoalThePlannerAndTheRooms) {
  Decision d;
  d.kind = Decision::Kind::kGoal;
  d.planner = Decision::Planner::k3d;
  d.scan_id = 9;
  d.mode = ExploreMode::kRooms;
  d.goal.x_m = 1;
  d.goal.y_m = 2;
  d.goal.yaw_rad = 3;
  d.room = 4;
  Room r;
  r.id = 4;
  d.new_rooms.push_back(r);
  d.rooms_done = {1};
  const DecisionMessage m = ToMessage(d);
  EXPECT_EQ(m.scan_id, 9);
  EXPECT_EQ(m.decision, "goal");
  EXPECT_EQ(m.mode, "rooms");
  EXPECT_EQ(m.planner, "3d");
  EXPECT_EQ(m.room, 4);
  EXPECT_TRUE(m.has_goal);
  EXPECT_EQ(m.goal_y_m, 2);
  EXPECT_EQ(m.rooms_detected, std::vector<int>{4});
  EXPECT_EQ(m.rooms_done, std::vector<int>{1});
  d.kind = Decision::Kind::kExplorationDone;
  EXPECT_FALSE(ToMessage(d).has_goal);
}

TEST(PoseMessageTest, RoundTripsAndRefusesMissingOrHugeValues) {
  PoseMessage p;
  p.x_m = 1.5;
  p.y_m = -2.0;
  p.z_m = 0.8;
  p.yaw_rad = M_PI / 2;
  PoseMessage back;
  std::string error;
  ASSERT_EQ(DecodePose(EncodePose(p), &back, &error), PayloadStatus::kOk) << error;
  EXPECT_EQ(back.x_m, 1.5);
  EXPECT_EQ(back.z_m, 0.8);
  const Eigen::Isometry3d T = ToTransform(back);
  // The sensor's x axis points along the world's y axis after a quarter turn.
  EXPECT_NEAR((T.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0,
              1e-12);
  EXPECT_NEAR((T.translation() - Eigen::Vector3d(1.5, -2.0, 0.8)).norm(), 0.0, 1e-12);
  EXPECT_EQ(DecodePose(R"({"x_m": 1, "y_m": 2, "z_m": 3})", &back, &error),
            PayloadStatus::kInvalid);
  EXPECT_NE(error.find("pose.yaw_rad"), std::string::npos) << error;
  EXPECT_EQ(DecodePose(R"({"x_m": 1e999, "y_m": 2, "z_m": 3, "yaw_rad": 0})", &back, &error),
            PayloadStatus::kInvalid);
}

TEST(HelloMessageTest, RoundTripsWithAndWithoutALastScan) {
  HelloMessage h;
  h.mode = "2d";
  h.scans = 7;
  h.last_scan_id = 12;
  h.last_stamp_s = 3.5;
  h.resumed_scans = 4;
  h.resumed_last_scan_id = 9;
  h.exploration_done = true;
  h.max_queue = 3;
  h.heartbeat_interval_s = 1.0;
  h.idle_timeout_s = 10.0;
  h.max_message_bytes = 1u << 20;
  HelloMessage back;
  std::string error;
  ASSERT_EQ(DecodeHello(EncodeHello(h), &back, &error), PayloadStatus::kOk) << error;
  EXPECT_EQ(back.scans, 7);
  EXPECT_EQ(back.last_scan_id, std::optional<int>(12));
  EXPECT_EQ(back.last_stamp_s, std::optional<double>(3.5));
  EXPECT_EQ(back.resumed_last_scan_id, std::optional<int>(9));
  EXPECT_TRUE(back.exploration_done);
  EXPECT_EQ(back.max_message_bytes, 1u << 20);
  ASSERT_EQ(DecodeHello(EncodeHello(HelloMessage{}), &back, &error), PayloadStatus::kOk) << error;
  EXPECT_FALSE(back.last_scan_id.has_value());
  EXPECT_FALSE(back.resumed_last_scan_id.has_value());
  EXPECT_FALSE(back.exploration_done);
  EXPECT_EQ(DecodeHello("roomex feed", &back, &error), PayloadStatus::kInvalid);
}

TEST(ScanMessageTest, TravelsInsideAFrame) {
  const Scan s = MakeTestScan(2, 300);
  FrameDecoder d;
  const FrameDecoder::Result r = d.Feed(EncodeFrame(MessageType::kScan, EncodeScan(s)));
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r.frames.size(), 1u);
  Scan back;
  ASSERT_EQ(DecodeScan(r.frames[0].payload, &back, nullptr), PayloadStatus::kOk);
  ExpectSameScan(s, back);
}

}  // namespace
}  // namespace roomex::io
