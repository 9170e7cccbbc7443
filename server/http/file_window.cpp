#include "file_window.h"

#include <algorithm>

namespace tessera {

void FileWindow::open(char const* path, boost::beast::file_mode, boost::beast::error_code& ec) {
  file_.open(path, boost::beast::file_mode::scan, ec);
  if (ec) return;
  fileSize_ = file_.size(ec);
  first_ = 0;
  length_ = fileSize_;
}

void FileWindow::narrow(uint64_t first, uint64_t length, boost::beast::error_code& ec) {
  first_ = std::min(first, fileSize_);
  length_ = std::min(length, fileSize_ - first_);
  file_.seek(first_, ec);
}

std::size_t FileWindow::read(void* buffer, std::size_t n, boost::beast::error_code& ec) {
  // The serializer asks for at most what size() said is left; a file that
  // shrank under us reads short, and the serializer reports the error.
  return file_.read(buffer, n, ec);
}

std::size_t FileWindow::write(void const*, std::size_t, boost::beast::error_code& ec) {
  ec = boost::system::errc::make_error_code(boost::system::errc::bad_file_descriptor);
  return 0;
}

}  // namespace tessera
