#include "common/io/proto_json.h"

#include <cmath>

#include <fmt/format.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>

namespace ero {
namespace {

namespace pb = google::protobuf;

void Write(const pb::Message& message, int indent, std::string& out);

// One value of `field` (the index-th when repeated).
std::string Value(const pb::Message& m, const pb::FieldDescriptor& f, int index, int indent) {
  const pb::Reflection& r = *m.GetReflection();
  const bool rep = f.is_repeated();
  switch (f.cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32:
      return fmt::format("{}", rep ? r.GetRepeatedInt32(m, &f, index) : r.GetInt32(m, &f));
    case pb::FieldDescriptor::CPPTYPE_INT64:
      return fmt::format("{}", rep ? r.GetRepeatedInt64(m, &f, index) : r.GetInt64(m, &f));
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      return fmt::format("{}", rep ? r.GetRepeatedUInt32(m, &f, index) : r.GetUInt32(m, &f));
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      return fmt::format("{}", rep ? r.GetRepeatedUInt64(m, &f, index) : r.GetUInt64(m, &f));
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return JsonNumber(rep ? r.GetRepeatedDouble(m, &f, index) : r.GetDouble(m, &f));
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      return JsonNumber(rep ? r.GetRepeatedFloat(m, &f, index) : r.GetFloat(m, &f));
    case pb::FieldDescriptor::CPPTYPE_BOOL:
      return (rep ? r.GetRepeatedBool(m, &f, index) : r.GetBool(m, &f)) ? "true" : "false";
    case pb::FieldDescriptor::CPPTYPE_ENUM:
      return JsonString((rep ? r.GetRepeatedEnum(m, &f, index) : r.GetEnum(m, &f))->name());
    case pb::FieldDescriptor::CPPTYPE_STRING:
      return JsonString(rep ? r.GetRepeatedString(m, &f, index) : r.GetString(m, &f));
    case pb::FieldDescriptor::CPPTYPE_MESSAGE: {
      if (!rep && !r.HasField(m, &f)) return "null";
      std::string inner;
      Write(rep ? r.GetRepeatedMessage(m, &f, index) : r.GetMessage(m, &f), indent, inner);
      return inner;
    }
  }
  return "null";
}

// `indent` < 0: all on one line.
void Write(const pb::Message& message, int indent, std::string& out) {
  const pb::Descriptor& d = *message.GetDescriptor();
  const bool pretty = indent >= 0;
  const std::string pad = pretty ? "\n" + std::string(static_cast<std::size_t>(indent + 2), ' ') : "";
  out += "{";
  for (int i = 0; i < d.field_count(); ++i) {
    const pb::FieldDescriptor& f = *d.field(i);
    out += (i == 0 ? "" : pretty ? "," : ", ") + pad + JsonString(f.name()) + ": ";
    if (!f.is_repeated()) {
      out += Value(message, f, 0, pretty ? indent + 2 : -1);
      continue;
    }
    const int n = message.GetReflection()->FieldSize(message, &f);
    out += "[";
    for (int k = 0; k < n; ++k) {
      out += (k == 0 ? "" : ", ") + Value(message, f, k, pretty ? indent + 2 : -1);
    }
    out += "]";
  }
  if (pretty && d.field_count() > 0) out += "\n" + std::string(static_cast<std::size_t>(indent), ' ');
  out += "}";
}

}  // namespace

std::string JsonNumber(double value) {
  return std::isfinite(value) ? fmt::format("{}", value) : "null";
}

std::string JsonString(std::string_view text) {
  std::string out = "\"";
  for (char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += fmt::format("\\u{:04x}", static_cast<int>(c));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string ToScriptJson(const pb::Message& message, bool pretty) {
  std::string out;
  Write(message, pretty ? 0 : -1, out);
  return out + "\n";
}

std::string ToJson(const google::protobuf::Message& message, bool pretty, bool all_fields) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = pretty;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = all_fields;
  std::string out;
  // Printing a well-formed message cannot fail.
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

Status ParseJson(std::string_view json, google::protobuf::Message* message) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(json.data(), json.size()), message, options);
  if (!status.ok()) return InvalidArgumentError(std::string(status.message()));
  return Status::Ok();
}

}  // namespace ero
