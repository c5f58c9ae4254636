#pragma once

/// @file
/// "Did you mean ...?" for misspelled config keys and options.
///
/// ClosestMatch returns the candidate nearest to `wrong` in Levenshtein distance (insertions,
/// deletions, substitutions), provided it is at most max(1, wrong.size() / 3) edits away;
/// otherwise, or if there are no candidates, "". Ties go to the earlier candidate.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace spinner::study {

std::size_t EditDistance(std::string_view a, std::string_view b);

std::string ClosestMatch(std::string_view wrong, const std::vector<std::string>& candidates);

}  // namespace spinner::study
