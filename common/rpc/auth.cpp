#include "common/rpc/auth.h"

#include <cstdlib>

#include <fmt/format.h>

#include "common/io/file.h"

namespace ero {
namespace {

constexpr const char* kHeader = "authorization";
constexpr const char* kBearer = "Bearer ";

// Compares without an early exit, so the time taken tells nothing about the token.
bool SameSecret(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

StatusOr<std::string> ReadFile(const std::string& path, const char* what) {
  StatusOr<std::string> text = ReadTextFile(path, 1 << 20);
  if (!text.ok()) return text.status().WithPrefix(what);
  return text;
}

std::string Trim(std::string s) {
  const char* space = " \t\r\n";
  s.erase(0, s.find_first_not_of(space));
  const std::size_t end = s.find_last_not_of(space);
  s.erase(end == std::string::npos ? 0 : end + 1);
  return s;
}

}  // namespace

Status CheckToken(const std::multimap<grpc::string_ref, grpc::string_ref>& metadata,
                  const Tokens& tokens, Role role) {
  const std::string& needed = role == Role::kClient ? tokens.client : tokens.worker;
  const std::string& other = role == Role::kClient ? tokens.worker : tokens.client;
  if (needed.empty()) return Status::Ok();
  const auto it = metadata.find(kHeader);
  if (it == metadata.end()) {
    return UnauthenticatedError(fmt::format(
        "this server needs a {} token (--token-file or {})",
        role == Role::kClient ? "client" : "worker",
        role == Role::kClient ? "ERO_TOKEN" : "ERO_WORKER_TOKEN"));
  }
  const std::string_view value(it->second.data(), it->second.size());
  const std::string_view bearer(kBearer);
  const std::string_view token =
      value.substr(0, bearer.size()) == bearer ? value.substr(bearer.size()) : value;
  if (SameSecret(token, needed)) return Status::Ok();
  if (!other.empty() && SameSecret(token, other)) {
    return PermissionDeniedError(role == Role::kClient
                                     ? "a worker token cannot call client operations"
                                     : "a client token cannot call worker operations");
  }
  return UnauthenticatedError("wrong token");
}

void AddToken(grpc::ClientContext& context, const std::string& token) {
  if (!token.empty()) context.AddMetadata(kHeader, kBearer + token);
}

StatusOr<std::string> ReadToken(const std::string& file, const char* env) {
  if (file.empty()) {
    const char* value = std::getenv(env);
    return value ? Trim(value) : std::string();
  }
  ERO_ASSIGN_OR_RETURN(std::string text, ReadFile(file, "token file"));
  std::string token = Trim(std::move(text));
  if (token.empty()) return InvalidArgumentError(fmt::format("token file {}: empty", file));
  if (token.find_first_of(" \t\r\n") != std::string::npos) {
    return InvalidArgumentError(fmt::format("token file {}: one token, without spaces", file));
  }
  return token;
}

StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(const TlsFiles& files,
                                                                     bool plaintext) {
  if (plaintext) return grpc::InsecureServerCredentials();
  if (files.cert.empty() || files.key.empty()) {
    return InvalidArgumentError("--tls-cert and --tls-key: TLS needs both (or --plaintext)");
  }
  ERO_ASSIGN_OR_RETURN(std::string cert, ReadFile(files.cert, "--tls-cert"));
  ERO_ASSIGN_OR_RETURN(std::string key, ReadFile(files.key, "--tls-key"));
  grpc::SslServerCredentialsOptions options(
      files.ca.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                       : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  if (!files.ca.empty()) {
    ERO_ASSIGN_OR_RETURN(std::string ca, ReadFile(files.ca, "--tls-ca"));
    options.pem_root_certs = ca;
  }
  options.pem_key_cert_pairs.push_back({key, cert});
  return grpc::SslServerCredentials(options);
}

StatusOr<std::shared_ptr<grpc::ChannelCredentials>> ChannelCredentials(const TlsFiles& files,
                                                                       bool plaintext) {
  if (plaintext) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions options;
  if (!files.ca.empty()) {
    ERO_ASSIGN_OR_RETURN(std::string ca, ReadFile(files.ca, "--tls-ca"));
    options.pem_root_certs = ca;
  }
  if (!files.cert.empty() || !files.key.empty()) {
    ERO_ASSIGN_OR_RETURN(std::string cert, ReadFile(files.cert, "--tls-cert"));
    ERO_ASSIGN_OR_RETURN(std::string key, ReadFile(files.key, "--tls-key"));
    options.pem_cert_chain = cert;
    options.pem_private_key = key;
  }
  return grpc::SslCredentials(options);
}

StatusOr<Connection> ConnectionFrom(const std::string& token_file, const char* env,
                                    const TlsFiles& tls, bool use_tls) {
  ERO_ASSIGN_OR_RETURN(std::string token, ReadToken(token_file, env));
  use_tls = use_tls || !tls.ca.empty() || !tls.cert.empty() || !tls.key.empty();
  StatusOr<std::shared_ptr<grpc::ChannelCredentials>> credentials = ChannelCredentials(tls, !use_tls);
  if (!credentials.ok()) return credentials.status();
  return Connection{std::move(token), *std::move(credentials)};
}

bool IsLoopback(const std::string& address) {
  const std::size_t colon = address.rfind(':');
  std::string host = colon == std::string::npos ? address : address.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  // 127.0.0.0/8, written as a dotted IPv4 address.
  const bool dotted = !host.empty() && host.find_first_not_of("0123456789.") == std::string::npos;
  return host == "localhost" || host == "::1" || (dotted && host.rfind("127.", 0) == 0);
}

}  // namespace ero
