#pragma once
// Small text helpers the library's readers and writers share.
#include <string>

namespace clrender::detail {

/// `s` with line breaks as spaces: an error message is one line by contract,
/// however a library it quotes words its own.
std::string one_line(std::string s);

/// A path's extension, lower case, with its dot (".png"; "" for none).
std::string lower_extension(const std::string& path);

}  // namespace clrender::detail
