// The farm's wire (proto/redis_wire.h): RESP replies as a Connection's
// reader (hiredis', bounded) reads them off the socket, turned into Reply
// trees by the conversion Connection::command applies, and the stream-entry
// fields the server and workers look up. An
// input that starts with "redis://" is a --queue URL instead, which must
// format back to an address that parses the same.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <hiredis/hiredis.h>

#include "redis_wire.h"

namespace {

void checkSameTree(const redisReply* r, const tessera::redis::Reply& out) {
  if (out.type != r->type) std::abort();
  if ((r->type == REDIS_REPLY_STRING || r->type == REDIS_REPLY_STATUS || r->type == REDIS_REPLY_ERROR) &&
      out.str != std::string(r->str, r->len))
    std::abort();
  if (r->type == REDIS_REPLY_ARRAY) {
    if (out.elements.size() != r->elements) std::abort();
    for (size_t i = 0; i < r->elements; ++i) checkSameTree(r->element[i], out.elements[i]);
  }
}

void readUrl(const std::string& url) {
  using namespace tessera::redis;
  Address a;
  try {
    a = parseUrl(url);
  } catch (const std::invalid_argument&) {
    return;
  }
  const Address b = parseUrl(formatUrl(a));
  if (b.host != a.host || b.port != a.port || b.db != a.db) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (text.rfind("redis://", 0) == 0) {
    readUrl(text);
    return 0;
  }
  redisReader* reader = tessera::redis::createReader();
  if (redisReaderFeed(reader, text.data(), text.size()) == REDIS_OK) {
    void* reply = nullptr;
    while (redisReaderGetReply(reader, &reply) == REDIS_OK && reply) {
      const auto* r = static_cast<const redisReply*>(reply);
      const tessera::redis::Reply out = tessera::redis::convert(r);
      checkSameTree(r, out);
      // What the server and the workers read of a stream entry.
      (void)tessera::redis::streamField(out, "task");
      (void)tessera::redis::streamField(out, "msg");
      freeReplyObject(reply);
      reply = nullptr;
    }
  }
  redisReaderFree(reader);
  return 0;
}
