// The version every command and the service's info reply report.
#pragma once

namespace shadepipe::server {

/// "MAJOR.MINOR.PATCH" of this build.
const char* version();

}  // namespace shadepipe::server
