// The whole DDS contract as one OMG IDL text: every file of idl/omnislam/ in
// include order, #include lines removed, embedded at build time. This is the
// data of the MCAP "omgidl" schema of every omnislam topic (the schema name is
// the type, e.g. "omnislam::msg::Image"), so Foxglove and @foxglove/omgidl-*
// can decode our CDR messages.
#pragma once

#include <string>

namespace omnislam::msg {

const std::string& idl_text();

}  // namespace omnislam::msg
