// One way to name enum values for options, configs and reports: a table of {value, name} per enum,
// with lookups both ways. An unknown name is an input error that lists the valid ones.
#pragma once
#include "core/error.hpp"
#include <cstddef>
#include <string>
#include <string_view>

namespace sc {

template <class E> struct Named {
    E value;
    const char* name;
};

template <class E, std::size_t N> const char* nameOf(const Named<E> (&table)[N], E value) {
    for (const auto& n : table)
        if (n.value == value) return n.name;
    return "?";
}

// `aliases`: further accepted spellings are entries with a repeated value (the first names it).
template <class E, std::size_t N>
E parseNamed(const Named<E> (&table)[N], std::string_view text, const char* what) {
    for (const auto& n : table)
        if (text == n.name) return n.value;
    std::string list;
    for (std::size_t i = 0; i < N; ++i)
        list += (i ? ", " : "") + std::string(table[i].name);
    inputError("unknown " + std::string(what) + " '" + std::string(text) + "' (" + list + ")");
}

} // namespace sc
