#include "evovox/fem/memory_estimate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <unistd.h>

#include "evovox/materials/input_error.h"

namespace evovox::fem {

std::size_t modal_model_elements(const VoxelLayout& envelope, int refinement) {
  const std::size_t k = static_cast<std::size_t>(std::max(refinement, 1));
  return envelope.occupied_count() * (envelope.is_2d() ? k * k : k * k * k);
}

std::size_t estimated_modal_model_bytes(std::size_t elements, int dimension) {
  const double e = static_cast<double>(elements);
  const double base = 32e6;  // the program and libraries before any model
  const double bytes = dimension == 2 ? 24e3 * e : 16e3 * std::pow(e, 4.0 / 3.0);
  return static_cast<std::size_t>(std::min(base + bytes, 1e19));
}

std::size_t physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return 0;
  return static_cast<std::size_t>(pages) * static_cast<std::size_t>(page);
}

void check_memory(std::size_t needed, std::size_t limit, const std::string& what) {
  const bool machine = limit == 0;
  if (machine) limit = physical_memory_bytes();
  if (limit == 0 || needed <= limit) return;
  char text[96];
  std::snprintf(text, sizeof text, "about %.1f GiB, more than the %.1f GiB", static_cast<double>(needed) / 1073741824.0,
                static_cast<double>(limit) / 1073741824.0);
  throw InputError(what + " needs " + text + (machine ? " of this machine" : " allowed by --max-memory") +
                   "; use a coarser mesh (fewer voxels), fewer --threads, or raise --max-memory");
}

}  // namespace evovox::fem
