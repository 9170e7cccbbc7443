#pragma once
// What `validate scene|probe FILE` prints: an uploaded asset parsed
// completely, its statistics as one JSON object. One definition for both
// binaries that run it: tessera-validate (the server's validator, built
// without Embree or OpenImageIO) and `tessera-worker validate`.
#include <string>

#include <nlohmann/json.hpp>

namespace tessera {

// kind is "scene" or "probe". Throws InputError for a file that is refused.
nlohmann::json assetStatistics(const std::string& kind, const std::string& path);

// The command line both binaries take (argv[1] == "validate" for the
// worker's subcommand, the program itself for tessera-validate): prints the
// JSON, returns 0; throws InputError with `usage` for a wrong command line.
int runValidate(int argc, char** argv, int firstPositional, const std::string& usage);

// What main() does with an exception, for tessera-validate as for the
// worker: the line on stderr ("PROGRAM: ...") and the exit status (2 for a
// refused file, 3 for a broken installation, 1 otherwise).
int reportFailure(const char* program);

}  // namespace tessera
