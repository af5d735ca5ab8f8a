// pace/core/text.h — splitting a list written in one string ("a:1,b:2", tab-separated fields).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace pace {

// The fields of `text` between `sep`s, empty ones included: "a,,b" -> {"a", "", "b"}, "" -> {""}.
inline std::vector<std::string> SplitFields(std::string_view text, char sep) {
  std::vector<std::string> out;
  for (size_t start = 0;;) {
    const size_t end = text.find(sep, start);
    out.emplace_back(
        text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start));
    if (end == std::string_view::npos) return out;
    start = end + 1;
  }
}

}  // namespace pace
