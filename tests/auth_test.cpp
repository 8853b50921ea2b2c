#include "common/rpc/auth.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_files.h"

namespace ero {
namespace {

using ::testing::HasSubstr;

using Metadata = std::multimap<grpc::string_ref, grpc::string_ref>;

TEST(AuthTest, EachServiceWantsItsOwnToken) {
  const Tokens tokens{"client-t", "worker-t"};
  const std::string key = "authorization";
  const std::string client = "Bearer client-t", worker = "Bearer worker-t", wrong = "Bearer nope";
  EXPECT_TRUE(CheckToken(Metadata{{key, client}}, tokens, Role::kClient).ok());
  EXPECT_TRUE(CheckToken(Metadata{{key, worker}}, tokens, Role::kWorker).ok());
  const Status none = CheckToken(Metadata{}, tokens, Role::kClient);
  EXPECT_EQ(none.code(), StatusCode::kUnauthenticated);
  EXPECT_THAT(none.message(), HasSubstr("needs a client token"));
  EXPECT_EQ(CheckToken(Metadata{{key, wrong}}, tokens, Role::kWorker).code(),
            StatusCode::kUnauthenticated);
  const Status swapped = CheckToken(Metadata{{key, worker}}, tokens, Role::kClient);
  EXPECT_EQ(swapped.code(), StatusCode::kPermissionDenied);
  EXPECT_THAT(swapped.message(), HasSubstr("a worker token cannot call client operations"));
  EXPECT_EQ(CheckToken(Metadata{{key, client}}, tokens, Role::kWorker).code(),
            StatusCode::kPermissionDenied);
  // A prefix of the token is not the token.
  const std::string prefix = "Bearer client-";
  EXPECT_EQ(CheckToken(Metadata{{key, prefix}}, tokens, Role::kClient).code(),
            StatusCode::kUnauthenticated);
  // No token configured: open.
  EXPECT_TRUE(CheckToken(Metadata{}, Tokens{}, Role::kClient).ok());
  EXPECT_TRUE(CheckToken(Metadata{}, Tokens{"c", ""}, Role::kWorker).ok());
}

TEST(AuthTest, TokensComeFromFilesOrTheEnvironment) {
  const auto dir = proc::Scratch("auth");
  std::ofstream(dir / "good") << "  s3cret\n";
  std::ofstream(dir / "empty") << "\n";
  std::ofstream(dir / "two") << "a b\n";
  EXPECT_EQ(*ReadToken((dir / "good").string(), "ERO_AUTH_TEST_UNSET"), "s3cret");
  EXPECT_THAT(ReadToken((dir / "empty").string(), "X").status().message(), HasSubstr("empty"));
  EXPECT_THAT(ReadToken((dir / "two").string(), "X").status().message(), HasSubstr("without spaces"));
  EXPECT_THAT(ReadToken((dir / "missing").string(), "X").status().message(),
              HasSubstr((dir / "missing").string()));
  setenv("ERO_AUTH_TEST_TOKEN", " from-env ", 1);
  EXPECT_EQ(*ReadToken("", "ERO_AUTH_TEST_TOKEN"), "from-env");
  EXPECT_EQ(*ReadToken("", "ERO_AUTH_TEST_UNSET"), "");
}

TEST(AuthTest, LoopbackIsOnlyThisMachine) {
  EXPECT_TRUE(IsLoopback("127.0.0.1:50051"));
  EXPECT_TRUE(IsLoopback("127.3.4.5:1"));
  EXPECT_TRUE(IsLoopback("localhost:80"));
  EXPECT_TRUE(IsLoopback("[::1]:50051"));
  EXPECT_FALSE(IsLoopback("0.0.0.0:50051"));
  EXPECT_FALSE(IsLoopback("10.0.0.1:50051"));
  EXPECT_FALSE(IsLoopback("127.example.com:50051"));
  EXPECT_FALSE(IsLoopback("[::]:50051"));
}

TEST(AuthTest, TlsNeedsItsFiles) {
  EXPECT_THAT(ServerCredentials(TlsFiles{}, false).status().message(), HasSubstr("--tls-key"));
  EXPECT_TRUE(ServerCredentials(TlsFiles{}, true).ok());
  EXPECT_THAT(ServerCredentials(TlsFiles{"/nonexistent.pem", "/nonexistent.key", ""}, false)
                  .status()
                  .message(),
              HasSubstr("/nonexistent.pem"));
  EXPECT_THAT(ChannelCredentials(TlsFiles{"", "", "/nonexistent-ca.pem"}, false).status().message(),
              HasSubstr("/nonexistent-ca.pem"));
}

}  // namespace
}  // namespace ero
