#pragma once
// Length-prefixed protobuf frames on a byte stream (pipe, socket): a 4-byte
// little-endian length, then that many bytes of a serialised message.
#include <google/protobuf/message_lite.h>

#include <cstdint>
#include <string>

namespace tessera {

constexpr uint32_t kMaxFrameBytes = 256u << 20;

// Both return false on end of stream or error (and set `error` when it is not a clean EOF).
bool writeFrame(int fd, const google::protobuf::MessageLite& message);
bool readFrame(int fd, google::protobuf::MessageLite& message, std::string* error = nullptr);

}  // namespace tessera
