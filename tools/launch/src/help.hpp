// The text of airs_launch --help (help.cpp).
#pragma once

namespace airs::launch {

extern const char* const kLaunchDescription;
extern const char* const kLaunchFooter;

}  // namespace airs::launch
