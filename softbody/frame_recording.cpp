#include "evovox/softbody/frame_recording.h"

namespace evovox::softbody {

void FrameRecording::start_frames(const SoftBody& body) {
  frame_times_s.clear();
  frames.clear();
  voxel_grid_coordinates = body.grid_coordinates();
  next_frame_s_ = body.time_s();
}

namespace {

void take(const SoftBody& body, FrameRecording& rec) {
  std::vector<Vec3> frame(body.voxel_count());
  for (std::size_t i = 0; i < body.voxel_count(); ++i) frame[i] = body.position(i);
  rec.frame_times_s.push_back(body.time_s());
  rec.frames.push_back(std::move(frame));
}

}  // namespace

void FrameRecording::record_frame_if_due(const SoftBody& body) {
  // 1e-12 s: a frame due exactly at a step's time is not lost to rounding.
  if (frame_interval_s <= 0.0 || body.time_s() + 1e-12 < next_frame_s_) return;
  take(body, *this);
  next_frame_s_ += frame_interval_s;
}

void FrameRecording::record_final_frame(const SoftBody& body) {
  if (frame_interval_s <= 0.0 || (!frame_times_s.empty() && frame_times_s.back() == body.time_s())) return;
  take(body, *this);
}

}  // namespace evovox::softbody
