#include "route_kit.h"

namespace tessera {

RouteKinds::RouteKinds(const ApiOptions& options, const std::string& uploadDir) {
  view.scope = Scope::View;
  admin.scope = Scope::Admin;
  upload.scope = Scope::Submit;
  upload.maxBodyBytes = options.maxUploadBytes;
  upload.runOn = RunOn::Uploads;
  upload.bodyFileDir = uploadDir;
  upload.tooLargeMessage = "the request body is larger than the server accepts (--max-upload-mb " +
                           std::to_string(options.maxUploadBytes >> 20) + ")";
  submitJson.scope = Scope::Submit;
  submitJson.jsonBody = true;
  submitJson.maxBodyBytes = options.maxJsonBytes;
  submitJson.tooLargeMessage = "the job description is larger than " + std::to_string(options.maxJsonBytes) + " bytes";
  submit.scope = Scope::Submit;
  health.runOn = RunOn::Loop;
}

}  // namespace tessera
