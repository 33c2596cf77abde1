# armada_xcdr1_generate(OUT_DIR <dir> IDL <armada.idl> CHECK_HEADER <ordinary armada.h>)
#
# The XCDR1 variant of armada's wire types, for peers that speak only XCDR1 (Fast DDS 2.x;
# scenario key dds.representation: xcdr1, docs/protocol.md#other-dds-implementations-fast-dds--ros-2):
# armada.idl with every @appendable turned @final, compiled by idlc, its descriptors renamed
# armada_<T>_desc -> armada_<T>_xcdr1_desc. The C structs are those of the ordinary armada.h
# (idlc's header does not depend on extensibility; CHECK_HEADER makes the build fail unless
# the variant's header equals it), the DDS type names stay "armada::<T>".
#
# Type information stays on, as idlc_generate has it for the ordinary types (no NO_TYPE_INFO
# there, no idlc -t here): with it, Cyclone refuses to match a final endpoint with an
# appendable one of the same type name (type consistency, policy 24) and says so; without
# it, a final reader matches the appendable writers and silently drops every sample.
#
# Produces <dir>/armada_xcdr1.c and <dir>/armada_xcdr1.h (which includes "armada.h": the
# ordinary generated folder must be on the include path too). Sets ARMADA_XCDR1_SOURCES in
# the caller's scope.
function(armada_xcdr1_generate)
  cmake_parse_arguments(A "" "OUT_DIR;IDL;CHECK_HEADER" "" ${ARGN})
  if(NOT A_OUT_DIR OR NOT A_IDL OR NOT A_CHECK_HEADER)
    message(FATAL_ERROR "armada_xcdr1_generate: OUT_DIR, IDL and CHECK_HEADER are required")
  endif()
  find_program(ARMADA_IDLC idlc REQUIRED)
  set(script ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/armada_xcdr1_gen.cmake)
  set(out_c ${A_OUT_DIR}/armada_xcdr1.c)
  set(out_h ${A_OUT_DIR}/armada_xcdr1.h)
  add_custom_command(
    OUTPUT ${out_c} ${out_h}
    COMMAND ${CMAKE_COMMAND} -DIDLC=${ARMADA_IDLC} -DIDL=${A_IDL} -DOUT_DIR=${A_OUT_DIR} -DCHECK_HEADER=${A_CHECK_HEADER}
            -P ${script}
    DEPENDS ${A_IDL} ${A_CHECK_HEADER} ${script}
    COMMENT "Generating the XCDR1 (@final) variant of ${A_IDL}"
    VERBATIM)
  set(ARMADA_XCDR1_SOURCES ${out_c} ${out_h} PARENT_SCOPE)
endfunction()
