// The part of an exception's text meant for a user of the program.
#pragma once

#include <deal.II/base/exceptions.h>

#include <exception>
#include <sstream>
#include <string>

namespace meniscus::fem
{
/// deal.II's what() carries file, line and a stack trace meant for developers; a user needs the
/// "additional information" part only. Other exceptions give their what().
inline std::string user_message(const std::exception &e)
{
  if (const auto *d = dynamic_cast<const dealii::ExceptionBase *>(&e))
    {
      std::ostringstream os;
      d->print_info(os);
      std::string s = os.str();
      while (!s.empty() && (s.back() == '\n' || s.back() == ' '))
        s.pop_back();
      const auto first = s.find_first_not_of(" \n");
      return first == std::string::npos ? std::string(d->get_exc_name()) : s.substr(first);
    }
  return e.what();
}
} // namespace meniscus::fem
