// The order a generation's tasks are handed out in: the longest predicted first (issue 16, goal
// 2), so that the generation does not end waiting for one slow evaluation started last. The order
// changes which worker evaluates what and when, never a result: a task's result depends on its
// genome, settings and seeds only.
#pragma once

#include <vector>

#include "common/genome/genome.h"
#include "server/neat/evolution.h"

namespace ero {

// A genome's predicted evaluation cost, in arbitrary units that grow with its simulation time:
// the parts of its phenotype (bodies, joints and drag faces are per part). Neurons and neural
// connections predict nothing beyond the parts: on the final population of a 300 x 50 swimming
// run, parts alone explain 59 % of the variance of the measured times, parts, neurons and
// connections together 60 % (docs/performance.md). `max_parts`: the project's limit.
double PredictedCost(const Genome& genome, int max_parts);
// The same for an individual, from the parts its validity test counted when it has them.
double PredictedCost(const Individual& individual, int max_parts);

// The indices 0..n-1 by decreasing cost; equal costs keep their order.
std::vector<int> LongestFirst(const std::vector<double>& costs);

}  // namespace ero
