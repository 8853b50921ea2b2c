// The validity test run before simulation and on every new genotype (thesis 2.2.5).
#pragma once

#include <string>

#include "common/genome/genome.h"
#include "common/phenotype/phenotype.h"

namespace ero {

struct ValidityOptions {
  int max_parts = 40;              // 2.2.5 (1): phenotype node count limit (open point)
  double min_part_volume = 0.001;  // 2.2.5 (3): smallest phenotype part volume, m^3 (open point)
  double max_part_side = 1.0;      // 3.4.1: longest side of any part after scaling, m
  double overlap_tolerance = 1e-4; // 2.2.5 (2): penetration depth still counted as touching, m
};

struct ValidityResult {
  bool valid = true;
  std::string reason;  // why not, naming the parts; empty when valid
  int parts = 0;       // the phenotype's parts, up to max_parts (PartCount)
};

// Tests a built phenotype: part count, part sizes and volumes, and no initial overlap between
// parts other than a parent and its child.
ValidityResult TestValidity(const Phenotype& phenotype, const ValidityOptions& options = {});

// Builds the phenotype of `genome` and tests it.
ValidityResult TestValidity(const Genome& genome, const ValidityOptions& options = {});

}  // namespace ero
