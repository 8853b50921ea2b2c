#include "common/phenotype/validity.h"

#include <algorithm>

#include <fmt/format.h>

#include "common/math/obb.h"

namespace ero {

namespace {

ValidityResult TooManyParts(const ValidityOptions& options) {
  return {false, fmt::format("more than {} parts", options.max_parts), options.max_parts};
}

ValidityResult Tested(const Phenotype& phenotype, const ValidityOptions& options) {
  // (1) Part count.
  if (phenotype.truncated || static_cast<int>(phenotype.parts.size()) > options.max_parts) {
    return TooManyParts(options);
  }
  // (3) Part sizes: scale factors must not build parts beyond the genotype's limits.
  for (std::size_t i = 0; i < phenotype.parts.size(); ++i) {
    const double side = 2.0 * phenotype.parts[i].half_extents.maxCoeff();
    if (side > options.max_part_side * (1.0 + 1e-12)) {
      return {false, fmt::format("part {} (node {}) has a side of {:.4g} m, above {:.4g}", i,
                                 phenotype.parts[i].node, side, options.max_part_side)};
    }
    const double volume = phenotype.parts[i].volume();
    if (volume < options.min_part_volume) {
      return {false, fmt::format("part {} (node {}) has volume {:.6g}, below {:.6g}", i,
                                     phenotype.parts[i].node, volume, options.min_part_volume)};
    }
  }
  // (2) Initial overlaps, except between parts joined by a joint.
  std::vector<OrientedBox> boxes;
  boxes.reserve(phenotype.parts.size());
  for (const PhenotypePart& p : phenotype.parts) {
    boxes.push_back(OrientedBox{p.position, p.rotation(), p.half_extents});
  }
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      const auto& a = phenotype.parts[i];
      const auto& b = phenotype.parts[j];
      if (a.parent == static_cast<int>(j) || b.parent == static_cast<int>(i)) continue;
      const double depth = PenetrationDepth(boxes[i], boxes[j]);
      if (depth > options.overlap_tolerance) {
        return {false, fmt::format("parts {} and {} overlap by {:.4g} m", i, j, depth)};
      }
    }
  }
  return {};
}

}  // namespace

ValidityResult TestValidity(const Phenotype& phenotype, const ValidityOptions& options) {
  ValidityResult result = Tested(phenotype, options);
  result.parts = std::min(static_cast<int>(phenotype.parts.size()), options.max_parts);
  return result;
}

ValidityResult TestValidity(const Genome& genome, const ValidityOptions& options) {
  // A genome of too many parts is refused before any is placed (a tenth to a sixth of the
  // attempts evolution makes at a child, and the largest phenotypes).
  const std::optional<Phenotype> phenotype = BuildPhenotypeWithin(genome, options.max_parts);
  return phenotype ? TestValidity(*phenotype, options) : TooManyParts(options);
}

}  // namespace ero
