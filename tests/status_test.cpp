#include "common/status/status.h"

#include <gtest/gtest.h>

namespace ero {
namespace {

TEST(StatusTest, OkByDefaultAndErrorsCarryCodeAndMessage) {
  EXPECT_TRUE(Status().ok());
  const Status s = InvalidArgumentError("nodes[0]: bad");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.ToString(), "INVALID_ARGUMENT: nodes[0]: bad");
  EXPECT_EQ(s.WithPrefix("a.json").message(), "a.json: nodes[0]: bad");
  EXPECT_TRUE(Status::Ok().WithPrefix("ignored").ok());
}

TEST(StatusTest, StatusOrHoldsValueOrError) {
  StatusOr<int> value = 7;
  ASSERT_TRUE(value.ok());
  EXPECT_EQ(*value, 7);
  StatusOr<int> error = NotFoundError("no project 7");
  EXPECT_FALSE(error.ok());
  EXPECT_EQ(error.status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace ero
