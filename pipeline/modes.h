// The exploration modes as policies over one recipe (pipeline/explorer.cc): which stages
// run after the 2D map is updated, and who decides first.
//   2d:       the 2D planner alone (paper section 2).
//   rooms:    room detection after every scan (section 3); a room the robot stands in
//             gets a voxel model and 3D next best views until done (section 4); 2D
//             exploration between rooms; at the end, detected rooms not yet entered.
//   global3d: one voxel model over everything explored, 3D views over all of it (the
//             complete 3D exploration the paper avoids, for comparison).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/explorer_state.h"

namespace roomex {

struct Decision;
using StageTimes = std::map<std::string, double>;  // stage name -> milliseconds

// The stages a policy owns, built once from the options.
struct ModeStages {
  const PipelineOptions& options;
  const Vectorize& vectorize;
  const RoomDetector& room_detector;
  const GridRoomDetector& grid_room_detector;
  const Nbv3d& nbv3d;
  const RoomEntry& room_entry;
};

class ModePolicy {
 public:
  virtual ~ModePolicy() = default;
  // Room detection on this scan's high band; false when the mode detects no rooms.
  virtual bool DetectRooms(const ModeStages&, const SliceResult&, int /*scan_id*/,
                           ExplorerState*, std::vector<Room>* /*found*/) const {
    return false;
  }
  // Feeds the scan to the voxel model(s); false when the mode keeps none.
  virtual bool IntegrateVoxels(const ModeStages&, const Scan&, ExplorerState*) const {
    return false;
  }
  // 3D planning before the 2D planner; true when it decided (a 3D goal, or done).
  virtual bool Decide3d(const ModeStages&, const DistanceField&, ExplorerState*, Decision*,
                        StageTimes*) const {
    return false;
  }
  // What the mode could not do on this scan (e.g. a room over the voxel budget), for the
  // decision's note; cleared by the call.
  virtual std::string TakeNote() const { return {}; }
  // When the 2D planner has no frontier left; true when it chose a goal.
  virtual bool DecideWithoutFrontier(const ModeStages&, const DistanceField&, ExplorerState*,
                                     Decision*) const {
    return false;
  }
};

std::unique_ptr<ModePolicy> MakeModePolicy(ExploreMode mode);

}  // namespace roomex
