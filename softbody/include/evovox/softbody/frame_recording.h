#pragma once
// Every voxel's position at a fixed interval of simulated time: the replays of `evovox serve`
// and the best_frames.csv of robot runs, for any task that runs a SoftBody.

#include <array>
#include <vector>

#include "evovox/softbody/soft_body.h"

namespace evovox::softbody {

struct FrameRecording {
  double frame_interval_s = 0.0;  // > 0: record frames (s of simulated time between them)
  std::vector<double> frame_times_s;
  std::vector<std::vector<Vec3>> frames;  // per frame, per simulated voxel
  std::vector<std::array<int, 3>> voxel_grid_coordinates;  // per simulated voxel

  // Clears the frames and takes the body's voxels; the first frame is due at the body's time.
  void start_frames(const SoftBody& body);
  // Records the body's positions when a frame is due (its time has reached the next frame's).
  void record_frame_if_due(const SoftBody& body);
  // Records the body's final positions unless the last frame was taken at its time already, so a
  // replay ends where the simulation did.
  void record_final_frame(const SoftBody& body);

 private:
  double next_frame_s_ = 0.0;
};

}  // namespace evovox::softbody
