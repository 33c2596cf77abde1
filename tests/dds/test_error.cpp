#include "armada/dds/error.hpp"

#include <gtest/gtest.h>

#include <string>

namespace armada::dds {
namespace {

TEST(error_test, check_passes_non_negative_values_through) {
  EXPECT_EQ(check(DDS_RETCODE_OK, "ok"), 0);
  EXPECT_EQ(check(42, "count"), 42);
}

TEST(error_test, check_throws_with_code_category_and_strretcode_text) {
  try {
    check(DDS_RETCODE_BAD_PARAMETER, "dds_frobnicate");
    FAIL() << "check did not throw";
  } catch (const error& e) {
    EXPECT_EQ(e.retcode(), DDS_RETCODE_BAD_PARAMETER);
    EXPECT_EQ(e.code().value(), DDS_RETCODE_BAD_PARAMETER);
    EXPECT_EQ(&e.code().category(), &dds_category());
    const std::string what = e.what();
    EXPECT_NE(what.find("dds_frobnicate"), std::string::npos) << what;
    EXPECT_NE(what.find(dds_strretcode(DDS_RETCODE_BAD_PARAMETER)), std::string::npos) << what;
  }
}

TEST(error_test, error_is_a_system_error) {
  EXPECT_THROW(check(DDS_RETCODE_TIMEOUT, "wait"), std::system_error);
}

TEST(error_test, category_names_itself_and_uses_strretcode) {
  EXPECT_STREQ(dds_category().name(), "dds");
  for (const dds_return_t rc : {DDS_RETCODE_ERROR, DDS_RETCODE_PRECONDITION_NOT_MET,
                                DDS_RETCODE_ALREADY_DELETED, DDS_RETCODE_TIMEOUT}) {
    EXPECT_EQ(make_error_code(rc).message(), dds_strretcode(rc));
    EXPECT_EQ(make_error_code(rc).value(), rc);
  }
}

TEST(error_test, check_on_a_call_with_a_bad_entity_throws) {
  constexpr dds_entity_t bogus = 123456789;
  try {
    check(dds_get_parent(bogus), "dds_get_parent");
    FAIL() << "check did not throw";
  } catch (const error& e) {
    EXPECT_LT(e.retcode(), 0);
    EXPECT_NE(std::string(e.what()).find(dds_strretcode(e.retcode())), std::string::npos);
  }
}

}  // namespace
}  // namespace armada::dds
