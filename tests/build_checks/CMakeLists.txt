# Checks on the build itself: the core links no exception machinery, the modules include only
# what their README allows, the sources are formatted, and the documents stay inside the
# repository with every link resolving.
set(zenith_core_archives "")
foreach(lib zenith_calib zenith_catalog zenith_hal zenith_firmware)
  get_target_property(lib_type ${lib} TYPE)
  if(lib_type STREQUAL "STATIC_LIBRARY")
    list(APPEND zenith_core_archives $<TARGET_FILE:${lib}>)
  endif()
endforeach()
get_property(hal_backends GLOBAL PROPERTY ZENITH_HAL_BACKENDS)
foreach(lib ${hal_backends})
  list(APPEND zenith_core_archives $<TARGET_FILE:${lib}>)
endforeach()
add_test(NAME build_check.core_has_no_exceptions
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_no_exceptions.sh ${CMAKE_NM} ${zenith_core_archives})
# The repository stands alone: nothing shipped points outside it, every document link resolves.
add_test(NAME build_check.no_outside_references
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_no_outside_references.sh ${PROJECT_SOURCE_DIR})
add_test(NAME build_check.document_links
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_document_links.sh ${PROJECT_SOURCE_DIR})
add_test(NAME build_check.module_dependencies
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_module_dependencies.sh ${PROJECT_SOURCE_DIR})
if(ZENITH_BUILD_TOOLS)
  set(zenith_installed bin/zenith share/zenith/stars.zcat share/zenith/stars.designations.tsv
    share/zenith/patterns.zpat)
  if(TARGET zenithd)
    list(APPEND zenith_installed bin/zenithd)
  endif()
  add_test(NAME build_check.install_layout
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh ${CMAKE_BINARY_DIR} ${zenith_installed})
endif()
