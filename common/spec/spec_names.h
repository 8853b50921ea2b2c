// One vocabulary for the names a user writes: a spec's enumerations accept the command line's
// spelling and their own in any case, with - or _ (`algorithm: neat`, `algorithm: NEAT`,
// `algorithm: HIERARCHICAL_NEAT` and `--algorithm hierarchical-neat` are the same), and every
// unknown name lists the valid ones and suggests the nearest ("did you mean").
#pragma once

#include <google/protobuf/descriptor.h>

#include <string>
#include <string_view>
#include <vector>

#include "common/status/status.h"

namespace ero {

// The value of `type` that `name` spells: its own name or a short one (algorithm: neat, ga,
// random), in any case, - for _. InvalidArgument "unknown NOUN 'x' (choose a, b or c; did you
// mean 'b'?)" otherwise.
StatusOr<int> EnumByName(const google::protobuf::EnumDescriptor& type, std::string_view name,
                         std::string_view noun = "value");

// The names to show for `type`'s values: the short ones where there are, else each value's own,
// lowercased with - for _ (the *_UNSPECIFIED value left out): "neat, ga or random".
std::string EnumChoices(const google::protobuf::EnumDescriptor& type);

// The name of `candidates` nearest to `name` (case and - or _ aside), when it is near enough to
// be a slip (an edit distance of at most a third of its length, and at least 1); else empty.
std::string NearestName(std::string_view name, const std::vector<std::string>& candidates);

// "; did you mean 'x'?" for NearestName, or nothing.
std::string DidYouMean(std::string_view name, const std::vector<std::string>& candidates);

// "a, b or c".
std::string OrList(const std::vector<std::string>& names);

// Every field name of ero.v1.ProjectSpec and the messages in it, as text format writes them
// (population_size) or, with `json`, as JSON does (populationSize).
std::vector<std::string> SpecFieldNames(bool json);

// A spec's text (format: text, or JSON when `json`) with every enumeration value of a field of
// ero.v1.ProjectSpec, at any depth, rewritten to its own name (EnumByName), so that the
// protobuf parser takes it. InvalidArgument "line L, column C: FIELD: unknown ..." at the first
// unknown name.
StatusOr<std::string> CanonicalEnumNames(std::string_view text, bool json);

}  // namespace ero
