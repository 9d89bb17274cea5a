#include "service/reply.h"

#include "proto/codec.h"
#include "proto/error.h"
#include "proto/fields.h"

namespace tcrl::service {

std::string ok_reply(const proto::Value& id, proto::Map fields, std::size_t max_bytes) {
  proto::Map reply = {{"v", proto::kProtocolVersion}, {"id", id}, {"ok", true}};
  for (auto& field : fields) reply.push_back(std::move(field));
  std::string body = proto::encode(proto::Value(std::move(reply)));
  if (body.size() > max_bytes) {
    return error_reply(id, proto::code::kLimit,
                       "the reply would have " + std::to_string(body.size()) + " bytes, the limit is " +
                           std::to_string(max_bytes) + " (--max-reply-bytes)");
  }
  return body;
}

std::string error_reply(const proto::Value& id, const std::string& code, const std::string& message,
                        proto::Map extra) {
  proto::Map error = {{"code", code}, {"message", message}};
  for (auto& field : extra) error.push_back(std::move(field));
  return proto::encode(proto::Value(
      proto::Map{{"v", proto::kProtocolVersion}, {"id", id}, {"ok", false}, {"error", std::move(error)}}));
}

}  // namespace tcrl::service
