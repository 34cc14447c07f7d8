#include "pipeline/explorer_state.h"

namespace roomex {

const char* ToString(RoomProgress::Status s) {
  switch (s) {
    case RoomProgress::Status::kPending: return "pending";
    case RoomProgress::Status::kActive: return "active";
    case RoomProgress::Status::kDone: return "done";
    case RoomProgress::Status::kUnreachable: return "unreachable";
  }
  return "?";
}

const char* ToString(RoomProgress::ClosedBecause c) {
  switch (c) {
    case RoomProgress::ClosedBecause::kOpen: return "open";
    case RoomProgress::ClosedBecause::kBelowVmin: return "best candidate sees fewer than V_min";
    case RoomProgress::ClosedBecause::kNoCandidate: return "no candidate position";
    case RoomProgress::ClosedBecause::kNoScannerLayer: return "no voxel layer at scanner height";
    case RoomProgress::ClosedBecause::kScanLimit: return "scan limit";
    case RoomProgress::ClosedBecause::kCannotEnter: return "no reachable position inside";
    case RoomProgress::ClosedBecause::kModelTooLarge: return "voxel model over voxel.max_voxels";
  }
  return "?";
}

RoomProgress::ClosedBecause ClosedBecauseOf(Nbv3dResult::Outcome o) {
  switch (o) {
    case Nbv3dResult::Outcome::kBelowVmin: return RoomProgress::ClosedBecause::kBelowVmin;
    case Nbv3dResult::Outcome::kNoCandidate: return RoomProgress::ClosedBecause::kNoCandidate;
    case Nbv3dResult::Outcome::kNoScannerLayer: return RoomProgress::ClosedBecause::kNoScannerLayer;
    case Nbv3dResult::Outcome::kView: break;
  }
  return RoomProgress::ClosedBecause::kOpen;
}

std::vector<Vec2> ExplorerState::Unreachable() const {
  std::vector<Vec2> out;
  out.reserve(given_up.size());
  for (const GivenUpGoal& g : given_up) out.push_back(g.goal_world);
  return out;
}

std::vector<Vec2> ExplorerState::Blocked() const {
  std::vector<Vec2> out;
  for (const GivenUpGoal& g : given_up)
    if (g.why.rfind("unreachable", 0) == 0) out.push_back(g.goal_world);
  return out;
}

std::vector<Vec2> ExplorerState::Spent() const {
  std::vector<Vec2> spent = visited;
  for (const GivenUpGoal& g : given_up) spent.push_back(g.goal_world);
  return spent;
}

Eigen::AlignedBox3d ExploredBoundsOf(const ExplorerState& s, const PipelineOptions& o) {
  const Vec2 lo = s.grid.origin_world();
  const Vec2 hi = lo + s.grid.resolution_m() * Vec2(s.grid.width(), s.grid.height());
  return Eigen::AlignedBox3d(
      Eigen::Vector3d(lo.x(), lo.y(), 0.0),
      Eigen::Vector3d(hi.x(), hi.y(), o.rooms.wall_height_m + o.voxel.ceiling_margin_m));
}

}  // namespace roomex
