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

}  // namespace
}  // namespace tessera::redis
