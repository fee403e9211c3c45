#pragma once
// What `evovox serve` shows and writes of a session's designs, wired here because only the
// command may know the physics and the exporters: robots' gaits (the locomotion task's
// simulation), beams' mode shapes (the modal solver) and design files (geometry's 3MF and STL,
// VoxCad's VXA).

#include <nlohmann/json.hpp>

#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/serve/run_server.h"

namespace evovox::cli {

// A robot's gait: its voxels ([x, y, z, material]) and every voxel's position (flat x, y, z, in
// metres) every `frame_interval_s`, after `settle_time_s` of settling and `cycles` actuation
// cycles of the locomotion task's default settings; the status and displacement as well.
nlohmann::json robot_gait(const VoxelLayout& layout, const MaterialLibrary& library, double settle_time_s, int cycles,
                          double frame_interval_s);

// A beam's lowest `modes` modes, clamped at x-min as `evovox tune` holds it: its voxels
// ([x, y, z, material]), and per mode the frequency (Hz) and the displacement of every voxel
// (the mean of its element's nodes, flat x, y, z), scaled so the largest is 1.
nlohmann::json beam_modes(const VoxelLayout& layout, const MaterialLibrary& library, int modes);

// 3MF, STL (one material's body) and VXA files of a design, written as `evovox export` writes
// them (millimetres, coplanar faces merged, the robots' default environment).
serve::DesignFile export_design(const VoxelLayout& layout, const std::string& format, int material);

}  // namespace evovox::cli
