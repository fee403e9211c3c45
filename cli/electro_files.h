#pragma once
// The files an electro run writes about its best robot: its score, every voxel's position and
// membrane phase over time, and a picture of the first wave (chapter 4's figure 4.4).

#include <filesystem>

#include "evovox/electro/electro_task.h"

namespace evovox::cli {

// Every frame's voxel positions and membrane phases as CSV (frame, time, voxel, grid cell,
// position, phase name).
void write_electro_frames_csv(const std::filesystem::path& path, const electro::ElectroRecording& recording);

// Simulates `phenotype` again with frames and writes best_electro.json, best_frames.csv and
// best_membrane.png into `dir`; returns the result.
electro::ElectroResult write_electro_files(const std::filesystem::path& dir, const VoxelLayout& phenotype,
                                           const MaterialLibrary& library, const electro::ElectroOptions& options);

}  // namespace evovox::cli
