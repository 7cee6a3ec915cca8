// Plots through Debian's gnuplot: the script goes to gnuplot's stdin, the PNG comes out of its
// pngcairo/png terminal. Returns an empty string on success, otherwise why it failed.
#pragma once

#include <string>

namespace muitare::server {

std::string run_gnuplot(const std::string& script);

// Quotes a path for a gnuplot string literal.
std::string gnuplot_quote(const std::string& path);

}  // namespace muitare::server
