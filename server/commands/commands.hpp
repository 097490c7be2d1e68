// The subcommands of the shadepipe executable. Each takes the arguments after its name and
// returns a process exit code (exit_codes.hpp).
#pragma once

#include <span>

namespace shadepipe::server {

int run_render(std::span<char*> args);
int run_info(std::span<char*> args);
int run_serve(std::span<char*> args);
int run_compare(std::span<char*> args);
int run_grade(std::span<char*> args);
int run_client(std::span<char*> args);

}  // namespace shadepipe::server
