// The wire/JSON form of an EvaluationResult.
#pragma once

#include "ero/v1/evaluation.pb.h"
#include "sim/evaluation.h"

namespace ero {

v1::EvaluationResult ToProto(const EvaluationResult& result);
v1::StopReason ToProto(StopReason reason);

}  // namespace ero
