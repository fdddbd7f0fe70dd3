# SPDX-License-Identifier: GPL-3.0-or-later
function(point_set_emd_3_add_example name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE CGAL::Point_set_EMD_3)
endfunction()
point_set_emd_3_add_example(emd_denoise_point_set)
point_set_emd_3_add_example(emd_enhance_point_set)
point_set_emd_3_add_example(emd_detect_feature_points)
point_set_emd_3_add_example(emd_smooth_point_set_example)
