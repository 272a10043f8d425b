# The Cortex-M7 link check of the freestanding core (ZENITH_CORE_ONLY with
# toolchain/cortex-m7.cmake, preset cortex-m7): zenith_m7_core links calib and the catalog
# reader into an STM32H7-sized image without any heap, and its size is printed after the link;
# zenith_m7_identifier links star identification the same way. Their *_qemu twins (another
# start-up) run under qemu-arm's user mode as CTests. zenith_m7_heap_canary is the core image
# plus one allocation; the CTest build_check.m7_heap_is_a_link_error builds it and expects the
# link to fail on the heap.
enable_language(ASM)
set(zenith_m7_sources
  ${CMAKE_CURRENT_SOURCE_DIR}/no_heap.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/catalog_image.S)
set(zenith_m7_catalog_file ${CMAKE_CURRENT_SOURCE_DIR}/stars_v5.zcat)
set_source_files_properties(catalog_image.S PROPERTIES
  COMPILE_DEFINITIONS "ZENITH_M7_CATALOG_FILE=\"${zenith_m7_catalog_file}\""
  OBJECT_DEPENDS ${zenith_m7_catalog_file})
set(zenith_m7_linker_script ${CMAKE_CURRENT_SOURCE_DIR}/stm32h7.ld)

function(zenith_m7_image target)
  add_executable(${target} ${zenith_m7_sources} ${ARGN})
  set_target_properties(${target} PROPERTIES SUFFIX .elf LINK_DEPENDS ${zenith_m7_linker_script})
  target_link_libraries(${target} PRIVATE zenith_calib zenith_catalog zenith_core_flags)
  target_link_options(${target} PRIVATE -nostartfiles -T${zenith_m7_linker_script}
    -Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map -Wl,--print-memory-usage)
endfunction()

find_program(ZENITH_M7_SIZE NAMES arm-none-eabi-size REQUIRED)
find_program(ZENITH_QEMU_ARM NAMES qemu-arm)
foreach(image core identifier)
  set(image_main ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  if(image STREQUAL "identifier")
    set(image_main ${CMAKE_CURRENT_SOURCE_DIR}/identifier_main.cpp)
  endif()
  zenith_m7_image(zenith_m7_${image} ${image_main} ${CMAKE_CURRENT_SOURCE_DIR}/startup.cpp)
  add_custom_command(TARGET zenith_m7_${image} POST_BUILD
    COMMAND ${ZENITH_M7_SIZE} $<TARGET_FILE:zenith_m7_${image}> VERBATIM)
  # The same code with the start-up for qemu-arm's user mode, run: its exit status is main's.
  if(ZENITH_QEMU_ARM)
    zenith_m7_image(zenith_m7_${image}_qemu ${image_main}
      ${CMAKE_CURRENT_SOURCE_DIR}/startup_qemu_user.cpp)
    add_test(NAME build_check.m7_${image}_runs_under_qemu
      COMMAND ${ZENITH_QEMU_ARM} -cpu max $<TARGET_FILE:zenith_m7_${image}_qemu>)
  endif()
endforeach()

zenith_m7_image(zenith_m7_heap_canary ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/startup.cpp ${CMAKE_CURRENT_SOURCE_DIR}/heap_canary.cpp)
set_target_properties(zenith_m7_heap_canary PROPERTIES EXCLUDE_FROM_ALL ON)
add_test(NAME build_check.m7_heap_is_a_link_error
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_heap_forbidden.sh ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR}
          zenith_m7_heap_canary)
