// redis://HOST:PORT[/DB] as the server's --queue and the worker's --queue take it.
#include "redis_wire.h"

#include <gtest/gtest.h>

#include <string>

namespace tessera::redis {
namespace {

void expectAddress(const std::string& url, const std::string& host, int port, int db) {
  const Address a = parseUrl(url);
  EXPECT_EQ(a.host, host) << url;
  EXPECT_EQ(a.port, port) << url;
  EXPECT_EQ(a.db, db) << url;
}

TEST(RedisUrl, HostPortAndDatabase) {
  expectAddress("redis://10.0.0.1:6380/2", "10.0.0.1", 6380, 2);
  expectAddress("redis://redis-host", "redis-host", 6379, 0);
}

TEST(RedisUrl, BracketedIpv6KeepsItsColons) {
  expectAddress("redis://[::1]:6390/3", "::1", 6390, 3);
  expectAddress("redis://[2001:db8::2]", "2001:db8::2", 6379, 0);
}

TEST(RedisUrl, RefusesWhatItCannotRead) {
  for (const char* url : {"http://x:6379", "redis://x:0", "redis://x:65536", "redis://x:63a", "redis://x:",
                          "redis://x:6379/", "redis://x:6379/-1", "redis://[::1", "redis://[]:6379",
                          "redis://[::1]6379", "redis://[::1]:"})
    EXPECT_THROW(parseUrl(url), std::invalid_argument) << url;
}

TEST(RedisUrl, FormatReadsBackTheSameAddress) {
  for (const char* url : {"redis://10.0.0.1:6380/2", "redis://[::1]:6390", "redis://host:6379"}) {
    const Address a = parseUrl(url);
    EXPECT_EQ(formatUrl(a), url);
    expectAddress(formatUrl(a), a.host, a.port, a.db);
  }
}

// Found by fuzz_redis_wire: hiredis 0.14 allocated 8 GB for "*999999999".
TEST(RedisReader, RefusesAnArrayDeclaringMoreThanAMillionElements) {
  redisReader* reader = createReader();
  const std::string huge = "*" + std::to_string((1 << 20) + 1) + "\r\n:1\r\n";
  ASSERT_EQ(redisReaderFeed(reader, huge.data(), huge.size()), REDIS_OK);
  void* reply = nullptr;
  EXPECT_EQ(redisReaderGetReply(reader, &reply), REDIS_ERR);
  EXPECT_EQ(reply, nullptr);
  redisReaderFree(reader);
}

TEST(RedisReader, ReadsStreamEntriesAsHiredisDoes) {
  redisReader* reader = createReader();
  const std::string entry = "*2\r\n$3\r\n1-0\r\n*2\r\n$4\r\ntask\r\n$3\r\nabc\r\n";
  ASSERT_EQ(redisReaderFeed(reader, entry.data(), entry.size()), REDIS_OK);
  void* reply = nullptr;
  ASSERT_EQ(redisReaderGetReply(reader, &reply), REDIS_OK);
  ASSERT_NE(reply, nullptr);
  const Reply r = convert(static_cast<redisReply*>(reply));
  EXPECT_EQ(r.elements.size(), 2u);
  EXPECT_EQ(streamField(r, "task"), "abc");
  freeReplyObject(reply);
  redisReaderFree(reader);
}

}  // namespace
}  // namespace tessera::redis
