#include "server/project/morphology.h"

#include <algorithm>
#include <map>

namespace ero {

GenerationMorphology MorphologyOf(const GenerationRecord& record) {
  GenerationMorphology m;
  if (record.results.empty()) return m;
  const EvaluationResult& best = WorstEvaluation(record.results[static_cast<std::size_t>(record.best)]);
  m.best_parts = best.parts;
  m.best_driven_joints = best.driven_joints;
  m.best_reflection = best.reflection;
  m.best_recursion = best.recursion;
  m.best_max_turn = best.max_turn;
  m.best_wave_joints = best.wave_joints;
  std::map<int, int> by_parts;
  double parts = 0.0;
  for (const IndividualResult& r : record.results) {
    const EvaluationResult& e = WorstEvaluation(r);
    parts += e.parts;
    ++by_parts[e.parts];
    m.rotors += e.max_turn > kRotorTurn ? 1 : 0;
    m.undulating += e.wave_joints >= kUndulatingJoints ? 1 : 0;
    m.reflecting += e.reflection ? 1 : 0;
    m.recursing += e.recursion ? 1 : 0;
  }
  const auto n = static_cast<double>(record.results.size());
  m.mean_parts = parts / n;
  int modal = 0;
  for (const auto& [count, members] : by_parts) modal = std::max(modal, members);
  m.modal_parts_share = modal / n;
  return m;
}

}  // namespace ero
