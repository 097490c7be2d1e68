#include "service/version.hpp"

namespace shadepipe::server {

const char* version() {
  return "0.1.0";
}

}  // namespace shadepipe::server
