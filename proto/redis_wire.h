#pragma once
// The farm's wire on Redis Streams: key names, and a small blocking hiredis
// connection with binary-safe commands. The server and the workers both use
// it; each thread holds its own connection (hiredis contexts are not shared).
//
//   tessera:tasks     stream of RenderTask (field "task"), consumer group "workers"
//   tessera:results   stream of WorkerToServer (field "msg") + the task's entry id
//                     (field "entry"), consumer group "server"
//   tessera:worker:ID heartbeat (Heartbeat message), with a TTL
//   tessera:cancel:JOB set when a job is canceled; workers check it
#include <hiredis/hiredis.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace tessera::redis {

constexpr const char* kTaskStream = "tessera:tasks";
constexpr const char* kTaskGroup = "workers";
constexpr const char* kResultStream = "tessera:results";
constexpr const char* kResultGroup = "server";
constexpr const char* kWorkerKeyPrefix = "tessera:worker:";
constexpr const char* kCancelKeyPrefix = "tessera:cancel:";

struct Address {
  std::string host = "127.0.0.1";
  int port = 6379;
  int db = 0;
};
// redis://HOST:PORT[/DB], HOST a name, an IPv4 address or a bracketed IPv6
// address ([::1]); throws std::invalid_argument.
Address parseUrl(const std::string& url);
// The URL parseUrl reads back as `a`.
std::string formatUrl(const Address& a);

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Reply {
  int type = REDIS_REPLY_NIL;
  std::string str;  // string, status and error replies
  long long integer = 0;
  std::vector<Reply> elements;
  bool isNil() const { return type == REDIS_REPLY_NIL; }
  bool isError() const { return type == REDIS_REPLY_ERROR; }
};

// The RESP reader a Connection reads replies with: hiredis' own, except that
// a multi-bulk reply declaring more than 2^20 elements is an error (hiredis
// 0.14 would allocate for all of them first). Free it with redisReaderFree.
redisReader* createReader();

// A hiredis reply as Connection::command returns it (the RESP reader's tree, copied).
Reply convert(const redisReply* reply);

// The value of `name` in a stream entry reply ([id, [k1, v1, k2, v2, ...]]); "" if absent.
std::string streamField(const Reply& entry, const std::string& name);

class Connection {
 public:
  // Throws Error if Redis cannot be reached within timeoutSeconds.
  Connection(const Address& address, double timeoutSeconds);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Throws Error when the connection breaks; Redis error replies come back as replies.
  Reply command(const std::vector<std::string>& args);

 private:
  redisContext* context_ = nullptr;
};

}  // namespace tessera::redis
