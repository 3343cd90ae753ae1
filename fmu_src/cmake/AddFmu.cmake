# AddFmu.cmake -- add_fmu(): one FMI 2.0 co-simulation FMU from the shared
# glue (fmu_src/common) and one model directory.
#
#   add_fmu(NAME DIR [RESOURCES file...] [TEST])
#
# NAME  modelIdentifier = binary name = archive name (${CMAKE_BINARY_DIR}/fmus/NAME.fmu)
# DIR   model directory holding model.c (+ other .c/.h); skipped when there is no model.c
# RESOURCES  extra files copied into resources/; in addition DIR/resources/* and the
#       files listed in DIR/resources.list (one path per line, relative to the
#       repository root, '#' comments) are copied.
# TEST  do not install (test-only FMU)
#
# Needs: FMI2_HEADERS_DIR, ROTORFLAP_COMMON_DIR, ROTORFLAP_GENERATED_DIR,
#        ROTORFLAP_FMU_INSTALL_DIR (set in fmu_src/CMakeLists.txt).

if(CMAKE_SYSTEM_NAME STREQUAL "Windows")
    set(_fmu_platform win64)
elseif(CMAKE_SYSTEM_NAME STREQUAL "Darwin")
    set(_fmu_platform darwin64)
else()
    set(_fmu_platform linux64)
endif()

function(rotorflap_warnings target)
    set_target_properties(${target} PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
    if(MSVC)
        target_compile_options(${target} PRIVATE /W4 /WX)
    else()
        target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
    endif()
endfunction()

# a shared library must resolve every symbol at link time (FMUs need only libc/libm)
function(rotorflap_no_undefined target)
    if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
        target_link_options(${target} PRIVATE "LINKER:--no-undefined")
    endif()
endfunction()

function(add_fmu NAME DIR)
    cmake_parse_arguments(ARG "TEST" "" "RESOURCES" ${ARGN})
    get_filename_component(dir "${DIR}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    if(NOT EXISTS "${dir}/model.c")
        message(STATUS "add_fmu: ${NAME}: ${dir}/model.c does not exist yet, FMU skipped")
        return()
    endif()

    file(GLOB model_c CONFIGURE_DEPENDS "${dir}/*.c")
    file(GLOB model_h CONFIGURE_DEPENDS "${dir}/*.h")
    file(GLOB common_c CONFIGURE_DEPENDS "${ROTORFLAP_COMMON_DIR}/*.c")
    file(GLOB common_h CONFIGURE_DEPENDS "${ROTORFLAP_COMMON_DIR}/*.h")
    file(GLOB generated_h "${ROTORFLAP_GENERATED_DIR}/*.h")
    set(gen_md_c "${ROTORFLAP_COMMON_DIR}/gen_md.c")
    set(glue_c ${common_c})
    list(REMOVE_ITEM glue_c "${gen_md_c}")
    set(includes "${ROTORFLAP_COMMON_DIR}" "${dir}" "${ROTORFLAP_GENERATED_DIR}" "${FMI2_HEADERS_DIR}")

    set(stage "${CMAKE_BINARY_DIR}/fmu_stage/${NAME}")
    set(fmu "${CMAKE_BINARY_DIR}/fmus/${NAME}.fmu")

    # the binary: glue + model, no function prefix
    add_library(${NAME} SHARED ${glue_c} ${model_c})
    target_include_directories(${NAME} PRIVATE ${includes})
    rotorflap_warnings(${NAME})
    set_target_properties(${NAME} PROPERTIES PREFIX "" OUTPUT_NAME "${NAME}"
        C_VISIBILITY_PRESET hidden
        LIBRARY_OUTPUT_DIRECTORY "${stage}/binaries/${_fmu_platform}"
        RUNTIME_OUTPUT_DIRECTORY "${stage}/binaries/${_fmu_platform}")
    if(NOT MSVC)
        target_link_libraries(${NAME} PRIVATE m)
    endif()
    rotorflap_no_undefined(${NAME})

    # host program writing modelDescription.xml from MODEL_INFO
    add_executable(${NAME}_gen_md ${common_c} ${model_c})
    target_include_directories(${NAME}_gen_md PRIVATE ${includes})
    rotorflap_warnings(${NAME}_gen_md)
    if(NOT MSVC)
        target_link_libraries(${NAME}_gen_md PRIVATE m)
    endif()

    # everything that goes into sources/ (flat: fmpy compile uses sources/ as include dir)
    set(src_files ${glue_c} ${model_c} ${common_h} ${model_h} ${generated_h})
    set(src_names "")
    foreach(f IN LISTS glue_c model_c)
        get_filename_component(n "${f}" NAME)
        list(APPEND src_names "${n}")
    endforeach()

    # resources
    set(res_files ${ARG_RESOURCES})
    file(GLOB res_dir_files CONFIGURE_DEPENDS "${dir}/resources/*")
    list(APPEND res_files ${res_dir_files})
    if(EXISTS "${dir}/resources.list")
        set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${dir}/resources.list")
        file(STRINGS "${dir}/resources.list" lines)
        foreach(line IN LISTS lines)
            string(STRIP "${line}" line)
            if(line STREQUAL "" OR line MATCHES "^#")
                continue()
            endif()
            get_filename_component(p "${line}" ABSOLUTE BASE_DIR "${PROJECT_SOURCE_DIR}")
            if(NOT EXISTS "${p}")
                message(FATAL_ERROR "add_fmu: ${NAME}: resource ${line} (from ${dir}/resources.list) does not exist")
            endif()
            list(APPEND res_files "${p}")
        endforeach()
    endif()

    add_custom_command(OUTPUT "${stage}/modelDescription.xml"
        COMMAND ${NAME}_gen_md "${stage}/modelDescription.xml" ${src_names}
        DEPENDS ${NAME}_gen_md
        COMMENT "Generating ${NAME} modelDescription.xml" VERBATIM)

    set(zip_items modelDescription.xml binaries sources)
    set(res_cmds "")
    if(res_files)
        list(APPEND zip_items resources)
        set(res_cmds COMMAND ${CMAKE_COMMAND} -E make_directory "${stage}/resources"
                     COMMAND ${CMAKE_COMMAND} -E copy ${res_files} "${stage}/resources/")
    endif()
    add_custom_command(OUTPUT "${fmu}"
        COMMAND ${CMAKE_COMMAND} -E rm -rf "${stage}/sources" "${stage}/resources" "${fmu}"
        COMMAND ${CMAKE_COMMAND} -E make_directory "${stage}/sources" "${CMAKE_BINARY_DIR}/fmus"
        COMMAND ${CMAKE_COMMAND} -E copy ${src_files} "${stage}/sources/"
        ${res_cmds}
        COMMAND ${CMAKE_COMMAND} -E tar cf "${fmu}" --format=zip ${zip_items}
        WORKING_DIRECTORY "${stage}"
        DEPENDS "${stage}/modelDescription.xml" ${NAME} ${src_files} ${res_files}
        COMMENT "Packing ${NAME}.fmu" VERBATIM)
    add_custom_target(${NAME}_fmu ALL DEPENDS "${fmu}")

    if(NOT ARG_TEST)
        install(FILES "${fmu}" DESTINATION "${ROTORFLAP_FMU_INSTALL_DIR}")
    endif()
endfunction()
