// What bodies a generation holds (docs/data.md, generations.csv): its best's parts, driven
// joints, reflection, recursion, largest one-way joint turn and travelling wave, and how the
// population spreads over part counts, rotors, undulating swimmers, reflection and recursion.
// Each individual is taken in the environment that set its fitness (WorstEvaluation). Pure.
#pragma once

#include "server/project/project.h"

namespace ero {

struct GenerationMorphology {
  // The generation's best.
  int best_parts = 0;
  int best_driven_joints = 0;
  bool best_reflection = false;
  bool best_recursion = false;
  double best_max_turn = 0.0;  // rad
  int best_wave_joints = 0;
  // The population.
  double mean_parts = 0.0;
  double modal_parts_share = 0.0;  // share holding the commonest part count
  int rotors = 0;       // a joint turned more than a whole turn one way (kRotorTurn)
  int undulating = 0;   // a travelling wave along at least two joints
  int reflecting = 0;   // bodies using reflection
  int recursing = 0;    // bodies using recursion
};

GenerationMorphology MorphologyOf(const GenerationRecord& record);

}  // namespace ero
