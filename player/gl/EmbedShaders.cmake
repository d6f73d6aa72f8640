# Writes OUT: one `inline constexpr const char* k<Name>Glsl` per file in SOURCES (a raw string
# literal of the file's text; reconstruct.glsl -> kReconstructGlsl).
set(text "// Generated from player/shaders/*.glsl by player/gl/EmbedShaders.cmake; do not edit.\n#pragma once\n\nnamespace eigenpack::gl {\n")
foreach(src ${SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  string(SUBSTRING ${stem} 0 1 first)
  string(TOUPPER ${first} first)
  string(SUBSTRING ${stem} 1 -1 rest)
  file(READ ${src} body)
  string(APPEND text "inline constexpr const char* k${first}${rest}Glsl = R\"EPGLSL(${body})EPGLSL\";\n")
endforeach()
string(APPEND text "} // namespace eigenpack::gl\n")
file(WRITE ${OUT}.tmp "${text}")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
