// The Levenshtein distance between two words: letters to change, insert or delete to turn one
// into the other. "Did you mean ...?" for a misspelt scenario key or command comes from it.
#pragma once

#include <cstddef>
#include <string_view>

namespace tracklab {

std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace tracklab
