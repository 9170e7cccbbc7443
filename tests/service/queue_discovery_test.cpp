// The queue a worker joins when the server names it: Redis beside the server
// (a loopback address in the server's own URL) is reached at the server's host.
#include "queue_discovery.h"

#include <gtest/gtest.h>

namespace tessera {
namespace {

TEST(QueueUrlSeenFrom, LoopbackRedisIsReachedAtTheServersHost) {
  EXPECT_EQ(queueUrlSeenFrom("redis://127.0.0.1:6379", "10.0.0.2"), "redis://10.0.0.2:6379");
  EXPECT_EQ(queueUrlSeenFrom("redis://localhost:6390/4", "render-server"), "redis://render-server:6390/4");
  EXPECT_EQ(queueUrlSeenFrom("redis://[::1]:6379", "10.0.0.2"), "redis://10.0.0.2:6379");
}

TEST(QueueUrlSeenFrom, IPv6ServerHostGetsBrackets) {
  EXPECT_EQ(queueUrlSeenFrom("redis://127.0.0.1:6379/1", "2001:db8::2"), "redis://[2001:db8::2]:6379/1");
}

TEST(QueueUrlSeenFrom, OtherUrlsAreLeftAsTheyAre) {
  // Redis on a host of its own: every worker reaches it by that name.
  EXPECT_EQ(queueUrlSeenFrom("redis://10.0.0.1:6379", "10.0.0.2"), "redis://10.0.0.1:6379");
  // This worker runs beside the server: loopback reaches Redis here too.
  EXPECT_EQ(queueUrlSeenFrom("redis://127.0.0.1:6379", "127.0.0.1"), "redis://127.0.0.1:6379");
  EXPECT_EQ(queueUrlSeenFrom("redis://127.0.0.1:6379", "::1"), "redis://127.0.0.1:6379");
  // Unreadable: returned for the caller's check to explain.
  EXPECT_EQ(queueUrlSeenFrom("redis://127.0.0.1:0", "10.0.0.2"), "redis://127.0.0.1:0");
}

}  // namespace
}  // namespace tessera
