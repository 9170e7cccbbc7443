#pragma once
// `tessera-worker validate scene FILE` / `validate probe FILE`: parses an
// uploaded asset completely and prints its statistics as one JSON object.
// The server runs this in a child process, so that a hostile file that
// crashes or exhausts a parser cannot take the service down.
namespace tessera {
int runValidateCommand(int argc, char** argv);  // argv[1] == "validate"
}
