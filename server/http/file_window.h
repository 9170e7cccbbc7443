#pragma once
// A byte range of a file as Beast's File concept, so that a download (a
// whole asset or one range of it) is sent from disk through Beast's fixed
// buffer: basic_file_body sends a File from its position for size() bytes.
#include <cstdint>

#include <boost/beast/core/file.hpp>

namespace tessera {

class FileWindow {
 public:
  using native_handle_type = boost::beast::file::native_handle_type;

  FileWindow() = default;
  FileWindow(FileWindow&&) = default;
  FileWindow& operator=(FileWindow&&) = default;

  // Read-only: the mode is ignored (downloads never write).
  void open(char const* path, boost::beast::file_mode mode, boost::beast::error_code& ec);
  // The bytes [first, first + length) of the open file; the whole file until then.
  void narrow(uint64_t first, uint64_t length, boost::beast::error_code& ec);
  uint64_t fileSize() const { return fileSize_; }

  bool is_open() const { return file_.is_open(); }
  native_handle_type native_handle() const { return file_.native_handle(); }
  void native_handle(native_handle_type fd) { file_.native_handle(fd); }
  void close(boost::beast::error_code& ec) { file_.close(ec); }
  std::uint64_t size(boost::beast::error_code& ec) const {
    ec = {};
    return length_;
  }
  std::uint64_t pos(boost::beast::error_code& ec) const { return file_.pos(ec) - first_; }
  void seek(std::uint64_t offset, boost::beast::error_code& ec) { file_.seek(first_ + offset, ec); }
  std::size_t read(void* buffer, std::size_t n, boost::beast::error_code& ec);
  std::size_t write(void const*, std::size_t, boost::beast::error_code& ec);

 private:
  boost::beast::file file_;
  uint64_t fileSize_ = 0, first_ = 0, length_ = 0;
};

}  // namespace tessera
