#pragma once
// What a modal model will cost in memory, known before any of it is allocated, so that a model
// too large for the machine is refused with the estimate instead of failing with bad_alloc
// minutes and gigabytes later.

#include <cstddef>
#include <string>

#include "evovox/materials/voxel_layout.h"

namespace evovox::fem {

// The most elements a modal model may have: a 131072-element 2-D solve takes 25 s and 3 GB
// (docs/performance.md), a design run needs thousands, and 3-D ones exceed memory first.
inline constexpr std::size_t kMaxModelElements = std::size_t{1} << 17;

// Elements of the model of `envelope` meshed with `refinement`^d elements per voxel.
std::size_t modal_model_elements(const VoxelLayout& envelope, int refinement);

// Peak bytes of one ModalModel and its solve for `elements` quadratic elements (Q8 when
// `dimension` is 2, H20 when 3): the mesh, K and M, CHOLMOD's factor and the Lanczos basis.
// Fitted to measured peaks (docs/hardening.md): about 24 kB per element in 2-D and
// 16 kB x elements^(4/3) in 3-D, where fill-in grows faster than the element count.
std::size_t estimated_modal_model_bytes(std::size_t elements, int dimension);

// The machine's physical memory (sysconf), 0 when unknown.
std::size_t physical_memory_bytes();

// Throws InputError saying `what` needs about `needed` bytes, more than `limit` (0: the
// machine's physical memory), and how to proceed.
void check_memory(std::size_t needed, std::size_t limit, const std::string& what);

}  // namespace evovox::fem
