#pragma once
// The embedded tile worker: the server spawns it with `--pipe` and talks to
// it over stdin/stdout in length-prefixed proto frames (ServerToWorker in,
// WorkerToServer out). Assets are read from the server's data directory.
#include <string>

namespace tessera {

struct PipeWorkerOptions {
  std::string dataDir;
  std::string workerId;
  int threads = 0;
};

// Returns the process exit code: 0 when the server closes the pipe.
int runPipeWorker(const PipeWorkerOptions& options);

}  // namespace tessera
