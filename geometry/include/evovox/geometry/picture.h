#pragma once
// Pictures of layouts and mode shapes as PNG files, drawn with Cairo.
//
// 2-D layouts: one square block per voxel, y up (paper-two: black stiff, white soft, as in the
// seed's figures 7.6-7.9). 3-D layouts: an isometric view of the outer voxel faces, shaded by
// face direction. Mode shapes: the structure drawn deformed over its grey undeformed outline,
// captioned with the mode number and frequency. Rendering only: nothing here feeds back into
// the physics.

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "evovox/fem/mesh.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::geometry {

struct PictureOptions {
  // Edge of one voxel on screen. 12 px makes the 40x10 beam a 480x120 picture.
  int pixels_per_voxel = 12;
  // The largest mode-shape displacement is drawn as this fraction of the structure's longest
  // side: mode shapes have no physical amplitude, only a shape.
  double deformation_fraction = 0.12;

  bool IsValid(std::string* error) const;
};

// Written atomically; throws InputError naming the path when it cannot be written.
void write_layout_png(const VoxelLayout& layout, const MaterialLibrary& library, const std::filesystem::path& path,
                      const PictureOptions& options = {});

// Several 3-D layouts of one palette drawn as write_layout_png draws one, in a grid of `columns`
// cells read row by row, each under its caption (chapter 4's figure 4.4: a robot's membrane
// phases over time). Throws InputError for no frames or a caption count unlike the frames'.
void write_layout_frames_png(const std::vector<VoxelLayout>& frames, const std::vector<std::string>& captions,
                             const MaterialLibrary& library, int columns, const std::filesystem::path& path,
                             const PictureOptions& options = {});

// A continuous design: each voxel of `envelope` coloured between `from` (fraction 0) and `to`
// (fraction 1); `fractions` has one entry per grid voxel (ignored outside the envelope). 3-D
// grids are drawn as their z-layers side by side, bottom layer first.
void write_fraction_png(const VoxelLayout& envelope, std::span<const double> fractions, const Rgb& from, const Rgb& to,
                        const std::filesystem::path& path, const PictureOptions& options = {});

// Mode `mode` (0-based) of `modes`, computed on `mesh` for `voxel_materials`.
void write_mode_shape_png(const fem::Mesh& mesh, std::span<const MaterialIndex> voxel_materials,
                          const MaterialLibrary& library, const fem::ModalResult& modes, int mode,
                          const std::filesystem::path& path, const PictureOptions& options = {});

// Every mode into `directory` as mode_01_<frequency>Hz.png ...; returns the paths written.
std::vector<std::filesystem::path> write_mode_shape_pngs(const fem::Mesh& mesh, std::span<const MaterialIndex> voxel_materials,
                                                         const MaterialLibrary& library, const fem::ModalResult& modes,
                                                         const std::filesystem::path& directory,
                                                         const PictureOptions& options = {});

}  // namespace evovox::geometry
