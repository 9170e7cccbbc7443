// tessera-server: the render service of CONTRACT "Binaries". Takes uploads
// and jobs over HTTP, hands tiles to worker processes through a WorkQueue,
// stitches results, checkpoints under --data and streams previews.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <thread>

#include <httplib.h>

#include "cli/arguments.h"
#include "http/api.h"
#include "jobs/job_spec.h"
#include "jobs/job_store.h"
#include "jobs/scheduler.h"
#include "queue/embedded_queue.h"
#include "queue/local_workers.h"
#include "queue/redis_queue.h"
#include "render/errors.h"
#include "storage/asset_store.h"
#include "storage/files.h"

namespace {

std::atomic<bool> gStopping{false};
httplib::Server* gServer = nullptr;

void onSignal(int) {
  gStopping = true;
  if (gServer) gServer->stop();
}

std::string executableDir() {
  std::error_code ec;
  return std::filesystem::read_symlink("/proc/self/exe", ec).parent_path().string();
}

bool isLoopback(const std::string& host) {
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1" || host == "[::1]";
}

void usage() {
  std::fprintf(stderr,
               "usage: tessera-server [--listen 127.0.0.1:8080] [--data DIR] [--workers N]\n"
               "         [--queue embedded|redis://HOST:PORT] [--lease-seconds S] [--token-file FILE]\n"
               "         [--threads-per-worker N] [--web DIR] [--max-upload-mb MB] [--max-size PX] [--max-spp N]\n");
}

int run(int argc, char** argv) {
  using tessera::InputError;
  const tessera::Arguments args(argc, argv, 1,
                                {"--listen", "--data", "--workers", "--queue", "--lease-seconds", "--token-file",
                                 "--threads-per-worker", "--web", "--max-upload-mb", "--max-size", "--max-spp"},
                                {"--help"});
  if (args.has("--help")) {
    usage();
    return 0;
  }
  if (!args.positional().empty()) throw InputError("command line", "unexpected argument '" + args.positional()[0] + "'");
  const std::string listen = args.get("--listen", "127.0.0.1:8080");
  const size_t colon = listen.rfind(':');
  if (colon == std::string::npos) throw InputError("command line", "--listen expects HOST:PORT");
  std::string host = listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  const int port = std::atoi(listen.substr(colon + 1).c_str());
  if (port <= 0 || port > 65535) throw InputError("command line", "--listen port must be 1..65535");

  std::string token;
  if (auto file = args.get("--token-file")) {
    if (!tessera::readFile(*file, token)) throw InputError(*file, "cannot read the token file");
    while (!token.empty() && (token.back() == '\n' || token.back() == '\r' || token.back() == ' ')) token.pop_back();
    if (token.size() < 16) throw InputError(*file, "the token must be at least 16 characters");
  }
  if (!isLoopback(host) && token.empty())
    throw InputError("command line", "refusing to listen on " + host + " without --token-file (anyone could submit jobs)");

  const std::string queueKind = args.get("--queue", "embedded");
  std::optional<tessera::redis::Address> redisAddress;
  if (queueKind != "embedded") {
    try {
      redisAddress = tessera::redis::parseUrl(queueKind);
    } catch (const std::invalid_argument& e) {
      throw InputError("command line", std::string("--queue: ") + e.what() + " (or 'embedded')");
    }
  }

  const std::string dataDir = std::filesystem::absolute(args.get("--data", "tessera-data")).string();
  tessera::makeDirectories(dataDir);

  tessera::JobLimits limits;
  limits.maxWidth = limits.maxHeight = int(args.getInt("--max-size", 8192, 1, 65536));
  limits.maxSpp = uint32_t(args.getInt("--max-spp", 65536, 1, 1 << 24));

  tessera::EmbeddedQueueOptions q;
  q.workerBinary = executableDir() + "/tessera-worker";
  q.dataDir = dataDir;
  q.workers = int(args.getInt("--workers", 1, 0, 256));
  q.threadsPerWorker = int(args.getInt("--threads-per-worker", 0, 0, 4096));
  q.leaseSeconds = args.getReal("--lease-seconds", 30.0);
  if (q.leaseSeconds <= 0) throw InputError("command line", "--lease-seconds must be > 0");
  if (access(q.workerBinary.c_str(), X_OK) != 0)
    throw InputError(q.workerBinary, "the worker binary is missing (it must sit beside tessera-server)");

  tessera::ApiOptions api;
  api.token = token;
  api.webDir = args.get("--web", executableDir() + "/../web");
  api.maxUploadBytes = size_t(args.getInt("--max-upload-mb", 512, 1, 1 << 20)) << 20;

  tessera::ValidatorOptions validator;
  validator.workerBinary = q.workerBinary;
  tessera::AssetStore assets(dataDir, validator);
  tessera::JobStore store(dataDir);
  std::unique_ptr<tessera::WorkQueue> queuePtr;
  std::unique_ptr<tessera::LocalWorkers> localFarmWorkers;
  if (redisAddress) {
    tessera::RedisQueueOptions r;
    r.address = *redisAddress;
    r.leaseSeconds = q.leaseSeconds;
    char hostName[256] = {0};
    ::gethostname(hostName, sizeof hostName - 1);
    r.owner = std::string(hostName) + ":" + std::filesystem::absolute(dataDir).lexically_normal().string();
    queuePtr = std::make_unique<tessera::RedisQueue>(r);
    if (q.workers > 0) {
      // Local workers join the farm like any other host's.
      std::vector<std::string> argv = {q.workerBinary, "--server", "http://" + (host == "0.0.0.0" ? std::string("127.0.0.1") : host) + ":" + std::to_string(port),
                                       "--queue", queueKind, "--lease-seconds", std::to_string(q.leaseSeconds),
                                       "--cache", dataDir + "/worker-cache"};
      if (q.threadsPerWorker > 0) argv.insert(argv.end(), {"--threads", std::to_string(q.threadsPerWorker)});
      else argv.insert(argv.end(), {"--threads", std::to_string(std::max(1, int(std::thread::hardware_concurrency()) / q.workers))});
      if (auto file = args.get("--token-file")) argv.insert(argv.end(), {"--token-file", std::filesystem::absolute(*file).string()});
      localFarmWorkers = std::make_unique<tessera::LocalWorkers>(argv, q.workers);
    }
  } else {
    queuePtr = std::make_unique<tessera::EmbeddedQueue>(q);
  }
  tessera::WorkQueue& queue = *queuePtr;
  tessera::Scheduler scheduler(queue, store, assets);
  scheduler.restore();

  httplib::Server server;
  // SSE streams hold a thread each: more than the library's default pool.
  server.new_task_queue = [] { return new httplib::ThreadPool(tessera::kHttpThreads); };
  installApi(server, assets, scheduler, queue, limits, api, gStopping);
  if (!server.bind_to_port(host.c_str(), port)) throw InputError("command line", "cannot listen on " + listen);

  gServer = &server;
  signal(SIGINT, onSignal);
  signal(SIGTERM, onSignal);
  queue.start(&scheduler);
  if (localFarmWorkers) localFarmWorkers->start();
  std::fprintf(stderr, "tessera-server: listening on http://%s:%d/ (data %s, queue %s, %d local worker(s))\n",
               host.c_str(), port, dataDir.c_str(), queueKind.c_str(), q.workers);
  server.listen_after_bind();
  gStopping = true;
  if (localFarmWorkers) localFarmWorkers->stop();
  queue.stop();
  store.flush();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const tessera::InputError& e) {
    std::fprintf(stderr, "tessera-server: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tessera-server: %s\n", e.what());
    return 1;
  }
}
