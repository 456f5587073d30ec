# Embeds .glsl files into a generated C++ source at build time, as a table name -> text.
# The generated file keeps the original file names so compile errors can name them.
set(TEXEL_EMBED_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/embed_shaders_script.cmake)

function(texel_embed_shaders out_var)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DOUT=${out} "-DFILES=${ARGN}" -P ${TEXEL_EMBED_SCRIPT}
    DEPENDS ${ARGN} ${TEXEL_EMBED_SCRIPT}
    COMMENT "Embedding shaders"
    VERBATIM)
  set(${out_var} ${out} PARENT_SCOPE)
endfunction()
