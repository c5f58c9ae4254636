#include "spinner/study/suggest.h"

#include <gtest/gtest.h>

namespace spinner::study {
namespace {

TEST(SuggestTest, EditDistance) {
  EXPECT_EQ(EditDistance("", ""), 0u);
  EXPECT_EQ(EditDistance("abc", ""), 3u);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(EditDistance("plant.masss", "plant.mass"), 1u);
}

TEST(SuggestTest, ClosestMatchWithinAThirdOfTheLength) {
  const std::vector<std::string> keys = {"plant.mass", "plant.motor.tau", "duration"};
  EXPECT_EQ(ClosestMatch("plant.masss", keys), "plant.mass");
  EXPECT_EQ(ClosestMatch("duraton", keys), "duration");
  EXPECT_EQ(ClosestMatch("xyz", keys), "");
  EXPECT_EQ(ClosestMatch("anything", {}), "");
  EXPECT_EQ(ClosestMatch("ab", {"ac", "ad"}), "ac");  // ties: the first
}

}  // namespace
}  // namespace spinner::examples
