// tessera-server: the render service of CONTRACT "Binaries". Takes uploads
// and jobs over HTTP, hands tiles to worker processes through a WorkQueue,
// stitches results, checkpoints under --data and streams previews.
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "cli/arguments.h"
#include "host_port.h"
#include "log.h"
#include "http/api.h"
#include "http/auth.h"
#include "http/guard.h"
#include "http/http_server.h"
#include "http/job_owners.h"
#include "http/quotas.h"
#include "jobs/job_spec.h"
#include "jobs/job_store.h"
#include "jobs/job_clock.h"
#include "jobs/retention.h"
#include "jobs/scheduler.h"
#include "queue/embedded_queue.h"
#include "queue/local_workers.h"
#include "queue/redis_queue.h"
#include "render/errors.h"
#include "storage/asset_store.h"
#include "storage/files.h"

namespace {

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
               "         [--threads-per-worker N] [--web DIR] [--max-upload-mb MB] [--max-size PX] [--max-spp N]\n"
               "         [--public-host NAME[,NAME...]] [--max-connections N] [--max-connections-per-client N]\n"
               "         [--max-event-streams N] [--max-event-streams-per-client N] [--stream-buffer-kb KB]\n"
               "         [--event-keepalive-ms MS] [--max-header-kb KB] [--max-headers N] [--idle-timeout-ms MS]\n"
               "         [--header-timeout-ms MS] [--body-timeout-ms MS] [--send-timeout-ms MS]\n"
               "         [--http-threads N] [--max-validations N] [--max-waiting-uploads N] [--validator FILE]\n"
               "         [--max-texture-megapixels MPX] [--max-probe-megapixels MPX] [--max-queued-jobs N]\n"
               "         [--max-queued-jobs-per-token N] [--max-storage-gb GB] [--keep-jobs-days D]\n"
               "         [--log-level debug|info|warn|error] [--log-format text|json]\n");
}

// Each connection holds a descriptor: as many as the hard limit allows.
int raiseDescriptorLimit() {
  rlimit r{};
  if (getrlimit(RLIMIT_NOFILE, &r) != 0) return 1024;
  r.rlim_cur = r.rlim_max;
  setrlimit(RLIMIT_NOFILE, &r);
  getrlimit(RLIMIT_NOFILE, &r);
  return r.rlim_cur > (1 << 20) ? (1 << 20) : int(r.rlim_cur);
}

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

// --log-level and --log-format (TESSERA_LOG_LEVEL / _FORMAT by default),
// passed on to the workers this server starts through the environment.
void configureLogging(const tessera::Arguments& args) {
  try {
    tessera::logging::configureFromFlags("tessera-server", args.get("--log-level"), args.get("--log-format"));
  } catch (const std::invalid_argument& e) {
    throw tessera::InputError("command line", e.what());
  }
  tessera::logging::exportToEnvironment();
}

int run(int argc, char** argv) {
  using tessera::InputError;
  const tessera::Arguments args(argc, argv, 1,
                                {"--listen", "--data", "--workers", "--queue", "--lease-seconds", "--token-file",
                                 "--threads-per-worker", "--web", "--max-upload-mb", "--max-size", "--max-spp",
                                 "--public-host", "--max-connections", "--max-connections-per-client",
                                 "--max-event-streams", "--max-event-streams-per-client", "--stream-buffer-kb",
                                 "--event-keepalive-ms", "--max-header-kb", "--max-headers", "--idle-timeout-ms",
                                 "--header-timeout-ms", "--body-timeout-ms", "--send-timeout-ms", "--http-threads",
                                 "--max-validations", "--max-waiting-uploads", "--max-texture-megapixels", "--validator",
                                 "--max-probe-megapixels", "--max-queued-jobs", "--max-queued-jobs-per-token",
                                 "--max-storage-gb", "--keep-jobs-days", "--log-level", "--log-format"},
                                {"--help"});
  if (args.has("--help")) {
    usage();
    return 0;
  }
  if (!args.positional().empty()) throw InputError("command line", "unexpected argument '" + args.positional()[0] + "'");
  configureLogging(args);
  const std::string listen = args.get("--listen", "127.0.0.1:8080");
  const auto hostPort = tessera::splitHostPort(listen);
  if (!hostPort || hostPort->host.empty() || !hostPort->port)
    throw InputError("command line", "--listen expects HOST:PORT (an IPv6 address in brackets), not '" + listen + "'");
  const auto portNumber = tessera::parsePort(*hostPort->port);
  if (!portNumber)
    throw InputError("command line", "--listen " + listen + ": the port must be a number 1..65535, not '" +
                                        *hostPort->port + "'");
  const std::string host = hostPort->host;
  const int port = *portNumber;

  std::vector<tessera::TokenEntry> tokens;
  if (auto file = args.get("--token-file")) {
    try {
      tokens = tessera::loadTokenFile(*file);
    } catch (const std::invalid_argument& e) {
      throw InputError(*file, e.what());
    }
  }
  if (!isLoopback(host) && tokens.empty())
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
  // Only a server that starts workers needs their binary: the farm's server
  // image (--workers 0 with Redis) has no tessera-worker, nor its libraries.
  if ((!redisAddress || q.workers > 0) && access(q.workerBinary.c_str(), X_OK) != 0)
    throw InputError(q.workerBinary, "the worker binary is missing (it must sit beside tessera-server)");

  tessera::HttpLimits http;
  const int descriptors = raiseDescriptorLimit();
  http.maxConnections = int(args.getInt("--max-connections", std::min(4096, std::max(64, descriptors - 256)), 1, 1 << 20));
  http.maxConnectionsPerClient = int(args.getInt("--max-connections-per-client", 256, 1, 1 << 20));
  http.maxEventStreams = int(args.getInt("--max-event-streams", 2048, 1, 1 << 20));
  http.maxEventStreamsPerClient = int(args.getInt("--max-event-streams-per-client", 32, 1, 1 << 20));
  http.streamBufferBytes = size_t(args.getInt("--stream-buffer-kb", 256, 1, 1 << 20)) << 10;
  http.eventKeepAliveMs = int(args.getInt("--event-keepalive-ms", 1000, 1, 3600 * 1000));
  http.eventPollMs = std::min(http.eventPollMs, http.eventKeepAliveMs);
  http.maxHeaderBytes = size_t(args.getInt("--max-header-kb", 16, 1, 1024)) << 10;
  http.maxHeaderCount = size_t(args.getInt("--max-headers", 100, 1, 10000));
  http.idleTimeoutMs = int(args.getInt("--idle-timeout-ms", 30000, 1, 3600 * 1000));
  http.headerTimeoutMs = int(args.getInt("--header-timeout-ms", 10000, 1, 3600 * 1000));
  http.bodyTimeoutMs = int(args.getInt("--body-timeout-ms", 60000, 1, 3600 * 1000));
  http.sendTimeoutMs = int(args.getInt("--send-timeout-ms", 60000, 1, 3600 * 1000));
  http.handlerThreads = int(args.getInt("--http-threads", 4, 1, 256));
  http.uploadThreads = int(args.getInt("--max-validations", 2, 1, 256));
  http.maxWaitingUploads = int(args.getInt("--max-waiting-uploads", 8, 0, 4096));
  const std::vector<std::string> publicHosts = splitList(args.get("--public-host", ""));

  tessera::ApiOptions api;
  api.webDir = args.get("--web", executableDir() + "/../web");
  api.maxUploadBytes = size_t(args.getInt("--max-upload-mb", 512, 1, 1 << 20)) << 20;

  tessera::ValidatorOptions validator;
  validator.validatorBinary = args.get("--validator", executableDir() + "/tessera-validate");
  if (access(validator.validatorBinary.c_str(), X_OK) != 0)
    throw InputError(validator.validatorBinary,
                     "the upload validator is missing (it sits beside tessera-server, or --validator names it)");
  validator.maxScenePixels = uint64_t(args.getInt("--max-texture-megapixels", 256, 1, 1 << 20)) * 1000000;
  validator.maxProbePixels = uint64_t(args.getInt("--max-probe-megapixels", 64, 1, 1 << 20)) * 1000000;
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
      std::vector<std::string> argv = {q.workerBinary, "--server", "http://" + tessera::joinHostPort(host == "0.0.0.0" ? std::string("127.0.0.1") : host == "::" ? std::string("::1") : host, port),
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

  tessera::Credentials credentials(tokens);
  tessera::JobOwners owners(dataDir);
  tessera::Router router;
  tessera::ApiGate gate(credentials, publicHosts);
  tessera::EventStreams streams(tessera::eventFetcher(scheduler), http.eventPollMs, http.eventKeepAliveMs);
  tessera::HttpServer server(router, gate, streams, http);
  api.httpMetrics = [&server] { return server.metricsText(); };
  tessera::QuotaOptions quotaOptions;
  quotaOptions.maxQueuedJobs = size_t(args.getInt("--max-queued-jobs", 1000, 1, 1 << 24));
  quotaOptions.maxQueuedJobsPerToken = size_t(args.getInt("--max-queued-jobs-per-token", 100, 1, 1 << 24));
  const double storageGb = args.getReal("--max-storage-gb", 0.0);
  if (storageGb < 0) throw InputError("command line", "--max-storage-gb must be >= 0 (0: no quota)");
  quotaOptions.maxStorageBytes = uint64_t(storageGb * 1e9);
  tessera::Quotas quotas(quotaOptions, dataDir, scheduler, owners);
  const double keepDays = args.getReal("--keep-jobs-days", 0.0);
  if (keepDays < 0) throw InputError("command line", "--keep-jobs-days must be >= 0 (0: keep ended jobs)");
  tessera::Retention retention(scheduler, keepDays);
  tessera::JobClock jobClock(scheduler);
  installApi(router, assets, scheduler, queue, limits, api, credentials, owners, quotas);
  std::string bindError;
  if (!server.bind(host, port, bindError)) throw InputError("command line", "cannot listen on " + listen + ": " + bindError);

  signal(SIGPIPE, SIG_IGN);
  queue.start(&scheduler);
  streams.start();
  retention.start();
  jobClock.start();
  if (localFarmWorkers) localFarmWorkers->start();
  tessera::logging::info("listening on http://" + tessera::joinHostPort(host, port) + "/ (data " + dataDir + ", queue " +
                         queueKind + ", " + std::to_string(q.workers) + " local worker(s))");
  server.run();
  jobClock.stop();
  retention.stop();
  streams.stop();
  if (localFarmWorkers) localFarmWorkers->stop();
  queue.stop();
  store.flush();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  namespace logging = tessera::logging;
  logging::configure("tessera-server", logging::levelFromEnvironment(), logging::formatFromEnvironment());
  try {
    return run(argc, argv);
  } catch (const tessera::InputError& e) {
    tessera::logging::error(e.what());
    return 2;
  } catch (const std::exception& e) {
    tessera::logging::error(e.what());
    return 1;
  }
}
