#include "redis_wire.h"

#include <cstdlib>
#include <optional>

#include "host_port.h"

namespace tessera::redis {

Address parseUrl(const std::string& url) {
  const std::string scheme = "redis://";
  if (url.rfind(scheme, 0) != 0) throw std::invalid_argument("expected redis://HOST:PORT[/DB], got '" + url + "'");
  std::string rest = url.substr(scheme.size());
  Address a;
  const size_t slash = rest.find('/');
  if (slash != std::string::npos) {
    const std::string db = rest.substr(slash + 1);
    char* end = nullptr;
    a.db = int(std::strtol(db.c_str(), &end, 10));
    if (db.empty() || *end != '\0' || a.db < 0) throw std::invalid_argument("bad Redis database in '" + url + "'");
    rest = rest.substr(0, slash);
  }
  const std::optional<HostPort> hp = splitHostPort(rest);
  if (!hp) throw std::invalid_argument("bad IPv6 address in '" + url + "': expected redis://[ADDRESS]:PORT");
  if (!hp->host.empty()) a.host = hp->host;
  if (hp->port) {
    const std::optional<int> port = parsePort(*hp->port);
    if (!port) throw std::invalid_argument("bad Redis port in '" + url + "'");
    a.port = *port;
  }
  return a;
}

std::string formatUrl(const Address& a) {
  return "redis://" + joinHostPort(a.host, a.port) + (a.db ? "/" + std::to_string(a.db) : "");
}

namespace {

// hiredis 0.14 allocates a multi-bulk reply's element array as its header
// declares it (hiredis 1.0 added a maxelements): "*999999999" costs 8 GB
// before one element arrives. No reply the farm reads comes near this (its
// XREADGROUP and XAUTOCLAIM counts are small).
constexpr int kMaxReplyElements = 1 << 20;

// hiredis' own functions (static in hiredis.c): those of a default reader.
const redisReplyObjectFunctions& hiredisFunctions() {
  static const redisReplyObjectFunctions fn = [] {
    redisReader* r = redisReaderCreate();
    const redisReplyObjectFunctions f = *r->fn;
    redisReaderFree(r);
    return f;
  }();
  return fn;
}

void* createBoundedArray(const redisReadTask* task, int elements) {
  if (elements > kMaxReplyElements) return nullptr;  // the reader fails with "Out of memory"
  return hiredisFunctions().createArray(task, elements);
}

}  // namespace

redisReader* createReader() {
  static redisReplyObjectFunctions fn = [] {
    redisReplyObjectFunctions f = hiredisFunctions();
    f.createArray = &createBoundedArray;
    return f;
  }();
  return redisReaderCreateWithFunctions(&fn);
}

Reply convert(const redisReply* r) {
  Reply out;
  out.type = r->type;
  switch (r->type) {
    case REDIS_REPLY_STRING:
    case REDIS_REPLY_STATUS:
    case REDIS_REPLY_ERROR:
      out.str.assign(r->str, r->len);
      break;
    case REDIS_REPLY_INTEGER:
      out.integer = r->integer;
      break;
    case REDIS_REPLY_ARRAY:
      for (size_t i = 0; i < r->elements; ++i) out.elements.push_back(convert(r->element[i]));
      break;
    default:
      break;
  }
  return out;
}

std::string streamField(const Reply& entry, const std::string& name) {
  if (entry.elements.size() < 2) return "";
  const auto& kv = entry.elements[1].elements;
  for (size_t i = 0; i + 1 < kv.size(); i += 2)
    if (kv[i].str == name) return kv[i + 1].str;
  return "";
}

Connection::Connection(const Address& address, double timeoutSeconds) {
  timeval tv;
  tv.tv_sec = long(timeoutSeconds);
  tv.tv_usec = long((timeoutSeconds - double(tv.tv_sec)) * 1e6);
  context_ = redisConnectWithTimeout(address.host.c_str(), address.port, tv);
  if (!context_ || context_->err) {
    const std::string why = context_ ? context_->errstr : "out of memory";
    if (context_) redisFree(context_);
    context_ = nullptr;
    throw Error("cannot connect to Redis at " + address.host + ":" + std::to_string(address.port) + ": " + why);
  }
  redisReaderFree(context_->reader);
  context_->reader = createReader();
  // Commands block at most this long beyond their own BLOCK time.
  timeval commandTimeout{30, 0};
  redisSetTimeout(context_, commandTimeout);
  if (address.db != 0) {
    Reply r = command({"SELECT", std::to_string(address.db)});
    if (r.isError()) {
      redisFree(context_);  // the destructor of a half-built object never runs
      context_ = nullptr;
      throw Error("Redis SELECT " + std::to_string(address.db) + ": " + r.str);
    }
  }
}

Connection::~Connection() {
  if (context_) redisFree(context_);
}

Reply Connection::command(const std::vector<std::string>& args) {
  if (!context_) throw Error("Redis connection is closed");
  std::vector<const char*> argv;
  std::vector<size_t> lens;
  for (const std::string& a : args) {
    argv.push_back(a.data());
    lens.push_back(a.size());
  }
  auto* reply = static_cast<redisReply*>(redisCommandArgv(context_, int(args.size()), argv.data(), lens.data()));
  if (!reply) {
    const std::string why = context_->errstr;
    redisFree(context_);
    context_ = nullptr;
    throw Error("Redis connection lost: " + why);
  }
  Reply out = convert(reply);
  freeReplyObject(reply);
  return out;
}

}  // namespace tessera::redis
