Real, rendered and modelled pixels of a few instances (depth in colour; in the last column, grey: rendered and real, red: rendered but not in the real annotation with depth, blue: real only):

.. image:: ../benchmarks/results/sim2real.png
   :alt: real against rendered pixels of six instances of both sequences


Written by ``benchmarks/bench_sim2real.py`` (numbers of one run; 32 instances of 8 frames, two sequences: cuboid seqC, mixed seqA; bundled meshes; OCID intrinsics fx = fy = 570.3 px unless said; 388 s).

Registration: ``skslice.scene.match_mesh`` — the mesh in one of its 6 likeliest stable resting poses (convex hull faces) on the table plane of ``fit_table_plane`` or on a support above it, 12 starting yaws per pose, each refined by a point-to-plane ICP over yaw and position (4 degrees of freedom) on 600 real points; the 4 best refined on all points, also with 6 degrees of freedom (kept when 20 % better: a leaning object), rendered into the real frame (closer real objects hide the render) and scored by the mean distance of the real points to the rendered visible surface plus 1 cm × the share of rendered pixels where the sensor sees more than 2 cm behind the render. Both clouds go through the same ``extract_objects``.

Ratios are real / render, geometric means over instances; ``extent_*``: range between the 1st and 99th percentiles along the registered object's long and short horizontal box axes and the table normal; ``depth_range``: the same along the optical axis; ``lowest``: height above the support under which 1 % of the points lie.

Overall
~~~~~~~

.. list-table::
   :header-rows: 1

   * - variant
     - sequence
     - instances
     - n_points
     - extent_long
     - extent_short
     - extent_up
     - depth_range
     - lowest real / render (mm, median)
     - lowest (ratio of the medians)
   * - render
     - seqC
     - 22
     - 0.852
     - 0.966
     - 0.961
     - 1.052
     - 0.882
     - 11.1 / 7.4
     - 1.504
   * - render
     - seqA
     - 10
     - 0.910
     - 0.943
     - 0.971
     - 0.911
     - 0.917
     - 22.8 / 10.9
     - 2.088
   * - render
     - all
     - 32
     - 0.870
     - 0.959
     - 0.964
     - 1.006
     - 0.893
     - 11.8 / 7.5
     - 1.568
   * - DepthNoise(70°, 0.5)
     - seqC
     - 22
     - 0.957
     - 0.981
     - 0.997
     - 1.629
     - 0.970
     - 11.1 / 19.7
     - 0.564
   * - DepthNoise(70°, 0.5)
     - seqA
     - 10
     - 1.071
     - 0.978
     - 1.021
     - 1.066
     - 1.051
     - 22.8 / 26.4
     - 0.863
   * - DepthNoise(70°, 0.5)
     - all
     - 32
     - 0.991
     - 0.980
     - 1.004
     - 1.427
     - 0.995
     - 11.8 / 22.1
     - 0.533
   * - SensorModel()
     - seqC
     - 22
     - 0.934
     - 0.980
     - 0.989
     - 1.074
     - 0.931
     - 11.1 / 11.2
     - 0.989
   * - SensorModel()
     - seqA
     - 10
     - 1.023
     - 0.974
     - 1.005
     - 0.935
     - 0.974
     - 22.8 / 15.4
     - 1.476
   * - SensorModel()
     - all
     - 32
     - 0.961
     - 0.978
     - 0.994
     - 1.028
     - 0.944
     - 11.8 / 12.0
     - 0.985
   * - SensorModel.dev_fit()
     - seqC
     - 22
     - 0.938
     - 0.982
     - 0.992
     - 1.074
     - 0.932
     - 11.1 / 11.2
     - 0.992
   * - SensorModel.dev_fit()
     - seqA
     - 10
     - 1.025
     - 0.975
     - 1.007
     - 0.935
     - 0.974
     - 22.8 / 15.5
     - 1.475
   * - SensorModel.dev_fit()
     - all
     - 32
     - 0.964
     - 0.980
     - 0.997
     - 1.028
     - 0.945
     - 11.8 / 12.0
     - 0.986
   * - SensorModel(far_erosion=0.78, table_band=0.0038)
     - seqC
     - 22
     - 0.942
     - 0.985
     - 0.991
     - 1.068
     - 0.942
     - 11.1 / 11.1
     - 0.998
   * - SensorModel(far_erosion=0.78, table_band=0.0038)
     - seqA
     - 10
     - 1.042
     - 0.980
     - 1.014
     - 0.941
     - 0.997
     - 22.8 / 15.2
     - 1.498
   * - SensorModel(far_erosion=0.78, table_band=0.0038)
     - all
     - 32
     - 0.972
     - 0.983
     - 0.998
     - 1.027
     - 0.959
     - 11.8 / 12.3
     - 0.959


The same for the 30 instances registered with a cost <= 5 mm (those the fit uses), and for variants of the model that are not fits (what changes the depth range; ``SensorModel(sigma_coef=0)``: no depth noise, quantisation kept; ``top_erosion`` set by hand):

.. list-table::
   :header-rows: 1

   * - variant
     - sequence
     - instances
     - n_points
     - extent_long
     - extent_short
     - extent_up
     - depth_range
     - lowest real / render (mm, median)
     - lowest (ratio of the medians)
   * - SensorModel()
     - cost <= 5 mm
     - 30
     - 1.009
     - 0.979
     - 1.029
     - 0.986
     - 0.945
     - 13.0 / 12.2
     - 1.072
   * - SensorModel.dev_fit()
     - cost <= 5 mm
     - 30
     - 1.012
     - 0.980
     - 1.033
     - 0.986
     - 0.945
     - 13.0 / 12.1
     - 1.073
   * - SensorModel(far_erosion=0.78, table_band=0.0038)
     - cost <= 5 mm
     - 30
     - 1.020
     - 0.983
     - 1.034
     - 0.984
     - 0.961
     - 13.0 / 12.5
     - 1.044
   * - SensorModel(sigma_coef=0)
     - seqC
     - 22
     - 0.934
     - 0.983
     - 0.991
     - 1.136
     - 0.957
     - 11.1 / 11.3
     - 0.983
   * - SensorModel(sigma_coef=0)
     - seqA
     - 10
     - 1.022
     - 0.971
     - 1.005
     - 0.978
     - 0.998
     - 22.8 / 15.6
     - 1.466
   * - SensorModel(sigma_coef=0)
     - all
     - 32
     - 0.961
     - 0.979
     - 0.995
     - 1.084
     - 0.970
     - 11.8 / 13.0
     - 0.906
   * - SensorModel(sigma_coef=0)
     - cost <= 5 mm
     - 30
     - 1.009
     - 0.980
     - 1.031
     - 1.032
     - 0.972
     - 13.0 / 13.0
     - 1.001
   * - SensorModel(top_erosion=1)
     - seqC
     - 22
     - 0.955
     - 0.989
     - 1.004
     - 1.073
     - 0.943
     - 11.1 / 11.1
     - 0.996
   * - SensorModel(top_erosion=1)
     - seqA
     - 10
     - 1.041
     - 0.978
     - 1.022
     - 0.935
     - 0.981
     - 22.8 / 15.8
     - 1.444
   * - SensorModel(top_erosion=1)
     - all
     - 32
     - 0.981
     - 0.986
     - 1.009
     - 1.028
     - 0.955
     - 11.8 / 11.8
     - 0.995
   * - SensorModel(top_erosion=1)
     - cost <= 5 mm
     - 30
     - 1.030
     - 0.986
     - 1.046
     - 0.985
     - 0.956
     - 13.0 / 12.0
     - 1.089
   * - SensorModel(top_erosion=2)
     - seqC
     - 22
     - 0.979
     - 1.003
     - 1.021
     - 1.073
     - 0.955
     - 11.1 / 11.1
     - 0.997
   * - SensorModel(top_erosion=2)
     - seqA
     - 10
     - 1.064
     - 0.986
     - 1.036
     - 0.934
     - 1.003
     - 22.8 / 15.6
     - 1.457
   * - SensorModel(top_erosion=2)
     - all
     - 32
     - 1.005
     - 0.998
     - 1.026
     - 1.028
     - 0.969
     - 11.8 / 11.8
     - 0.996
   * - SensorModel(top_erosion=2)
     - cost <= 5 mm
     - 30
     - 1.056
     - 0.998
     - 1.064
     - 0.985
     - 0.969
     - 13.0 / 12.0
     - 1.089
   * - SensorModel(far_erosion=0.78)
     - seqC
     - 22
     - 0.943
     - 0.985
     - 0.991
     - 1.074
     - 0.943
     - 11.1 / 11.4
     - 0.974
   * - SensorModel(far_erosion=0.78)
     - seqA
     - 10
     - 1.042
     - 0.980
     - 1.014
     - 0.944
     - 0.997
     - 22.8 / 15.5
     - 1.471
   * - SensorModel(far_erosion=0.78)
     - all
     - 32
     - 0.973
     - 0.983
     - 0.998
     - 1.031
     - 0.960
     - 11.8 / 12.4
     - 0.953
   * - SensorModel(far_erosion=0.78)
     - cost <= 5 mm
     - 30
     - 1.021
     - 0.983
     - 1.034
     - 0.989
     - 0.961
     - 13.0 / 12.8
     - 1.021
   * - SensorModel(far_erosion=0.5)
     - seqC
     - 22
     - 0.939
     - 0.983
     - 0.990
     - 1.074
     - 0.940
     - 11.1 / 11.4
     - 0.975
   * - SensorModel(far_erosion=0.5)
     - seqA
     - 10
     - 1.036
     - 0.976
     - 1.011
     - 0.943
     - 0.992
     - 22.8 / 15.5
     - 1.469
   * - SensorModel(far_erosion=0.5)
     - all
     - 32
     - 0.969
     - 0.981
     - 0.997
     - 1.031
     - 0.956
     - 11.8 / 12.4
     - 0.952
   * - SensorModel(far_erosion=0.5)
     - cost <= 5 mm
     - 30
     - 1.017
     - 0.981
     - 1.032
     - 0.989
     - 0.957
     - 13.0 / 12.8
     - 1.017
   * - SensorModel(far_erosion=1.5)
     - seqC
     - 22
     - 0.952
     - 0.989
     - 0.996
     - 1.074
     - 0.950
     - 11.1 / 11.4
     - 0.973
   * - SensorModel(far_erosion=1.5)
     - seqA
     - 10
     - 1.060
     - 0.988
     - 1.020
     - 0.947
     - 1.033
     - 22.8 / 15.6
     - 1.463
   * - SensorModel(far_erosion=1.5)
     - all
     - 32
     - 0.985
     - 0.989
     - 1.003
     - 1.032
     - 0.975
     - 11.8 / 12.4
     - 0.953
   * - SensorModel(far_erosion=1.5)
     - cost <= 5 mm
     - 30
     - 1.033
     - 0.988
     - 1.040
     - 0.990
     - 0.978
     - 13.0 / 12.8
     - 1.014


Within 5 % of 1 with ``SensorModel()``, all: n_points yes, extent_long yes, extent_short yes, extent_up yes, depth_range no, lowest yes.

Within 5 % of 1 with ``SensorModel()``, seqC: n_points no, extent_long yes, extent_short yes, extent_up no, depth_range no, lowest yes.

Within 5 % of 1 with ``SensorModel()``, seqA: n_points yes, extent_long yes, extent_short yes, extent_up no, depth_range yes, lowest no.

Within 5 % of 1 with ``SensorModel.dev_fit()``, all: n_points yes, extent_long yes, extent_short yes, extent_up yes, depth_range no, lowest yes.

Within 5 % of 1 with ``SensorModel.dev_fit()``, seqC: n_points no, extent_long yes, extent_short yes, extent_up no, depth_range no, lowest yes.

Within 5 % of 1 with ``SensorModel.dev_fit()``, seqA: n_points yes, extent_long yes, extent_short yes, extent_up no, depth_range yes, lowest no.

Within 5 % of 1 with ``SensorModel(far_erosion=0.78, table_band=0.0038)``, all: n_points yes, extent_long yes, extent_short yes, extent_up yes, depth_range yes, lowest yes.

Within 5 % of 1 with ``SensorModel(far_erosion=0.78, table_band=0.0038)``, seqC: n_points no, extent_long yes, extent_short yes, extent_up no, depth_range no, lowest yes.

Within 5 % of 1 with ``SensorModel(far_erosion=0.78, table_band=0.0038)``, seqA: n_points yes, extent_long yes, extent_short yes, extent_up no, depth_range yes, lowest no.

Over seeds of the model
~~~~~~~~~~~~~~~~~~~~~~~

Ratios real / model as above, mean ± standard deviation over 5 seeds of the model (seed s: instance i gets i + 1000 s; the tables above are seed 0):

.. list-table::
   :header-rows: 1

   * - model
     - instances
     - n_points
     - extent_long
     - extent_short
     - extent_up
     - depth_range
     - lowest
     - all six within 5 %
   * - SensorModel()
     - all
     - 0.961 ± 0.001
     - 0.977 ± 0.001
     - 0.994 ± 0.001
     - 1.028 ± 0.002
     - 0.947 ± 0.005
     - 0.954 ± 0.026
     - no
   * - SensorModel()
     - cost <= 5 mm
     - 1.008 ± 0.001
     - 0.978 ± 0.001
     - 1.029 ± 0.001
     - 0.983 ± 0.002
     - 0.947 ± 0.006
     - 1.042 ± 0.022
     - no
   * - SensorModel(far_erosion=0.78, table_band=0.0038)
     - all
     - 0.971 ± 0.001
     - 0.983 ± 0.000
     - 0.998 ± 0.000
     - 1.025 ± 0.002
     - 0.961 ± 0.004
     - 0.949 ± 0.013
     - no
   * - SensorModel(far_erosion=0.78, table_band=0.0038)
     - cost <= 5 mm
     - 1.019 ± 0.001
     - 0.983 ± 0.000
     - 1.034 ± 0.000
     - 0.981 ± 0.002
     - 0.963 ± 0.004
     - 1.039 ± 0.010
     - yes
   * - SensorModel(far_erosion=0.78)
     - all
     - 0.972 ± 0.001
     - 0.983 ± 0.000
     - 0.998 ± 0.000
     - 1.029 ± 0.002
     - 0.963 ± 0.004
     - 0.939 ± 0.018
     - no
   * - SensorModel(far_erosion=0.78)
     - cost <= 5 mm
     - 1.020 ± 0.001
     - 0.983 ± 0.000
     - 1.034 ± 0.000
     - 0.985 ± 0.002
     - 0.965 ± 0.004
     - 1.022 ± 0.008
     - yes
   * - SensorModel(far_erosion=0.5)
     - all
     - 0.968 ± 0.001
     - 0.981 ± 0.000
     - 0.997 ± 0.000
     - 1.029 ± 0.003
     - 0.956 ± 0.006
     - 0.934 ± 0.018
     - no
   * - SensorModel(far_erosion=0.5)
     - cost <= 5 mm
     - 1.016 ± 0.001
     - 0.981 ± 0.000
     - 1.032 ± 0.000
     - 0.985 ± 0.003
     - 0.957 ± 0.006
     - 1.017 ± 0.010
     - yes
   * - SensorModel(far_erosion=1.5)
     - all
     - 0.984 ± 0.001
     - 0.988 ± 0.000
     - 1.003 ± 0.000
     - 1.030 ± 0.002
     - 0.974 ± 0.004
     - 0.929 ± 0.024
     - no
   * - SensorModel(far_erosion=1.5)
     - cost <= 5 mm
     - 1.033 ± 0.001
     - 0.987 ± 0.000
     - 1.039 ± 0.000
     - 0.986 ± 0.002
     - 0.976 ± 0.005
     - 1.010 ± 0.018
     - yes


Where the modelled clouds keep too much
~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~

Missing share of the rendered pixels (not hidden by a closer real object), in the real frame and through ``SensorModel()`` (one seed), by depth rank within the instance (0: nearest to the camera) and by ring of the rendered silhouette (1: its contour):

.. list-table::
   :header-rows: 1

   * - depth rank
     - ring
     - pixels
     - real missing
     - modelled missing
   * - 0.00–0.05
     - ring 1
     - 199
     - 0.513
     - 0.789
   * - 0.00–0.05
     - rings 2–4
     - 797
     - 0.412
     - 0.020
   * - 0.00–0.05
     - ring 5 and in
     - 4511
     - 0.044
     - 0.020
   * - 0.05–0.80
     - ring 1
     - 3524
     - 0.495
     - 0.819
   * - 0.05–0.80
     - rings 2–4
     - 13177
     - 0.248
     - 0.048
   * - 0.05–0.80
     - ring 5 and in
     - 65660
     - 0.031
     - 0.024
   * - 0.80–0.95
     - ring 1
     - 2144
     - 0.646
     - 0.830
   * - 0.80–0.95
     - rings 2–4
     - 6024
     - 0.298
     - 0.043
   * - 0.80–0.95
     - ring 5 and in
     - 8306
     - 0.056
     - 0.031
   * - 0.95–1.00
     - ring 1
     - 2407
     - 0.653
     - 0.780
   * - 0.95–1.00
     - rings 2–4
     - 2962
     - 0.359
     - 0.054
   * - 0.95–1.00
     - ring 5 and in
     - 106
     - 0.170
     - 0.047


Rings lost by the depth step to the background
~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~

Rings of the rendered silhouette lost (missing shares of rings 1–4 summed; real: less the real shares of the 4 rings just outside, which misregistration fills), by the depth step from the contour to the real depth just outside the render, on the far rim (outward direction within 45° of the rendered depth's gradient) and on the other sides above the base; the instances registered with a cost <= 5 mm, one seed of each model:

.. list-table::
   :header-rows: 1

   * - contour
     - step
     - contour pixels
     - real (inner − outer)
     - SensorModel()
     - SensorModel(far_erosion=0.78, table_band=0.0038)
   * - far rim
     - < 5 mm
     - 489
     - 0.56 − 1.10 = -0.54
     - 1.09
     - 1.40
   * - far rim
     - 5–10 mm
     - 71
     - 1.84 − 0.34 = 1.50
     - 1.25
     - 1.48
   * - far rim
     - 10–20 mm
     - 139
     - 2.07 − 0.14 = 1.93
     - 1.14
     - 1.45
   * - far rim
     - 20–40 mm
     - 207
     - 1.77 − 0.01 = 1.76
     - 1.40
     - 1.85
   * - far rim
     - > 40 mm
     - 601
     - 1.62 − 0.02 = 1.60
     - 0.92
     - 1.61
   * - other sides
     - < 5 mm
     - 2342
     - 0.34 − 0.97 = -0.63
     - 0.94
     - 0.96
   * - other sides
     - 5–10 mm
     - 533
     - 1.17 − 0.51 = 0.66
     - 1.00
     - 1.01
   * - other sides
     - 10–20 mm
     - 423
     - 1.69 − 0.25 = 1.44
     - 0.97
     - 0.99
   * - other sides
     - 20–40 mm
     - 797
     - 1.91 − 0.08 = 1.83
     - 0.95
     - 0.98
   * - other sides
     - > 40 mm
     - 1852
     - 2.34 − 0.02 = 2.32
     - 0.90
     - 0.91


Per instance (plain render → SensorModel())
~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~

.. list-table::
   :header-rows: 1

   * - seq
     - frame
     - id
     - object
     - cost (mm)
     - support (mm)
     - tilted
     - n_points
     - extent_long
     - extent_short
     - extent_up
     - depth_range
     - lowest real / render / model (mm)
   * - seqC
     - 13-38-59
     - 3
     - 036_wood_block
     - 3.02
     - 0.0
     -  
     - 0.92 → 0.99
     - 0.96 → 0.98
     - 0.97 → 0.98
     - 1.03 → 1.03
     - 0.99 → 1.06
     - 8.1 / 7.5 / 10.8
   * - seqC
     - 13-39-23
     - 3
     - 036_wood_block
     - 3.03
     - 0.0
     -  
     - 0.92 → 0.98
     - 0.96 → 0.97
     - 0.97 → 0.99
     - 1.02 → 1.01
     - 0.99 → 1.00
     - 8.2 / 7.4 / 9.9
   * - seqC
     - 13-39-23
     - 4
     - 071_nine_hole_peg_test
     - 2.74
     - 2.9
     -  
     - 0.91 → 0.98
     - 0.95 → 0.97
     - 0.94 → 0.97
     - 0.94 → 1.00
     - 0.86 → 0.97
     - 15.2 / 7.7 / 13.7
   * - seqC
     - 13-39-48
     - 3
     - 036_wood_block
     - 2.92
     - 0.0
     -  
     - 0.92 → 1.00
     - 0.97 → 0.98
     - 0.97 → 0.99
     - 1.02 → 1.03
     - 1.00 → 1.08
     - 7.7 / 6.8 / 10.6
   * - seqC
     - 13-39-48
     - 4
     - 071_nine_hole_peg_test
     - 2.63
     - 3.1
     -  
     - 0.91 → 0.98
     - 0.95 → 0.97
     - 0.94 → 0.97
     - 0.86 → 0.92
     - 0.86 → 0.97
     - 17.3 / 7.2 / 13.4
   * - seqC
     - 13-39-48
     - 5
     - 077_rubiks_cube
     - 2.48
     - 83.8
     -  
     - 0.87 → 0.96
     - 0.97 → 1.00
     - 0.98 → 1.02
     - 0.92 → 0.92
     - 0.89 → 0.93
     - 11.0 / 3.9 / 6.5
   * - seqC
     - 13-40-48
     - 3
     - 036_wood_block
     - 2.99
     - 0.0
     -  
     - 0.92 → 1.00
     - 0.97 → 0.98
     - 0.97 → 0.98
     - 1.02 → 1.03
     - 1.00 → 1.06
     - 8.6 / 7.4 / 11.4
   * - seqC
     - 13-40-48
     - 4
     - 071_nine_hole_peg_test
     - 2.97
     - 3.0
     -  
     - 0.91 → 0.98
     - 0.95 → 0.97
     - 0.95 → 0.97
     - 1.15 → 1.22
     - 0.85 → 0.97
     - 15.9 / 7.2 / 13.1
   * - seqC
     - 13-40-48
     - 5
     - 077_rubiks_cube
     - 2.36
     - 83.5
     -  
     - 0.86 → 0.95
     - 0.98 → 0.99
     - 1.02 → 1.05
     - 0.92 → 0.88
     - 0.90 → 0.88
     - 11.2 / 4.3 / 4.9
   * - seqC
     - 13-40-48
     - 6
     - 004_sugar_box
     - 4.18
     - 0.0
     -  
     - 0.96 → 1.09
     - 0.97 → 0.97
     - 1.13 → 1.19
     - 0.95 → 0.97
     - 0.80 → 0.86
     - 13.7 / 9.4 / 14.1
   * - seqC
     - 13-40-48
     - 7
     - 009_gelatin_box
     - 8.11
     - 86.1
     -  
     - 0.42 → 0.46
     - 0.95 → 0.96
     - 0.58 → 0.60
     - 1.95 → 1.88
     - 0.95 → 0.93
     - -5.2 / 9.1 / 11.1
   * - seqC
     - 13-41-08
     - 3
     - 036_wood_block
     - 2.95
     - 0.0
     -  
     - 0.92 → 1.00
     - 0.97 → 0.98
     - 0.98 → 0.99
     - 1.01 → 1.01
     - 1.00 → 1.06
     - 9.2 / 7.4 / 10.6
   * - seqC
     - 13-41-08
     - 4
     - 071_nine_hole_peg_test
     - 2.70
     - 3.4
     -  
     - 0.91 → 0.98
     - 0.97 → 0.98
     - 0.97 → 1.00
     - 0.99 → 1.05
     - 0.98 → 0.97
     - 19.3 / 6.5 / 12.6
   * - seqC
     - 13-41-08
     - 5
     - 077_rubiks_cube
     - 2.33
     - 83.7
     -  
     - 0.87 → 0.94
     - 1.00 → 1.00
     - 1.03 → 1.05
     - 0.93 → 0.91
     - 0.87 → 0.86
     - 10.2 / 4.2 / 5.7
   * - seqC
     - 13-41-08
     - 6
     - 004_sugar_box
     - 4.06
     - 0.0
     -  
     - 0.96 → 1.08
     - 0.97 → 0.97
     - 1.12 → 1.17
     - 0.94 → 0.95
     - 0.78 → 0.86
     - 14.4 / 9.5 / 13.2
   * - seqC
     - 13-41-08
     - 7
     - 009_gelatin_box
     - 7.98
     - 86.2
     -  
     - 0.42 → 0.47
     - 0.96 → 0.98
     - 0.56 → 0.58
     - 1.96 → 2.00
     - 0.96 → 0.95
     - -6.0 / 9.2 / 12.2
   * - seqC
     - 13-41-35
     - 3
     - 036_wood_block
     - 2.96
     - 0.0
     -  
     - 0.92 → 1.00
     - 0.97 → 0.98
     - 0.98 → 0.99
     - 1.01 → 1.01
     - 1.00 → 1.06
     - 8.8 / 7.3 / 10.6
   * - seqC
     - 13-41-35
     - 4
     - 071_nine_hole_peg_test
     - 2.67
     - 3.0
     -  
     - 0.94 → 1.03
     - 0.98 → 1.00
     - 0.99 → 1.02
     - 1.58 → 1.99
     - 1.02 → 0.98
     - 17.0 / 16.7 / 26.1
   * - seqC
     - 13-41-35
     - 5
     - 077_rubiks_cube
     - 2.41
     - 83.8
     -  
     - 0.86 → 0.96
     - 0.98 → 0.99
     - 1.02 → 1.06
     - 0.93 → 0.91
     - 0.90 → 0.87
     - 9.8 / 3.7 / 5.5
   * - seqC
     - 13-41-35
     - 6
     - 004_sugar_box
     - 3.97
     - 0.0
     -  
     - 0.96 → 1.10
     - 0.97 → 0.97
     - 1.13 → 1.19
     - 0.96 → 0.99
     - 0.79 → 0.86
     - 12.4 / 9.3 / 14.3
   * - seqC
     - 13-41-35
     - 7
     - 009_gelatin_box
     - 2.70
     - 43.0
     -  
     - 0.92 → 1.06
     - 0.99 → 1.00
     - 1.25 → 1.34
     - 0.63 → 0.65
     - 0.65 → 0.72
     - 34.7 / 5.1 / 10.5
   * - seqC
     - 13-41-35
     - 9
     - 008_pudding_box
     - 2.47
     - 0.0
     - yes
     - 0.93 → 1.00
     - 0.92 → 0.95
     - 0.99 → 1.01
     - 1.24 → 1.20
     - 0.54 → 0.71
     - 20.2 / 30.1 / 30.5
   * - seqA
     - 13-13-53
     - 3
     - 053_mini_soccer_ball
     - 2.08
     - 17.8
     -  
     - 1.10 → 1.18
     - 1.02 → 1.05
     - 1.04 → 1.08
     - 0.98 → 1.03
     - 0.99 → 1.06
     - 45.5 / 44.4 / 49.9
   * - seqA
     - 13-13-53
     - 4
     - 052_extra_large_clamp
     - 4.51
     - 2.1
     - yes
     - 0.82 → 0.94
     - 0.91 → 0.93
     - 0.92 → 0.94
     - 0.93 → 0.85
     - 1.00 → 1.00
     - 9.7 / 7.5 / 6.9
   * - seqA
     - 13-16-51
     - 3
     - 053_mini_soccer_ball
     - 2.09
     - 17.8
     -  
     - 1.09 → 1.17
     - 1.05 → 1.08
     - 1.02 → 1.06
     - 0.97 → 1.01
     - 0.98 → 1.06
     - 46.7 / 45.5 / 50.9
   * - seqA
     - 13-16-51
     - 4
     - 052_extra_large_clamp
     - 4.01
     - 2.5
     - yes
     - 0.86 → 0.99
     - 0.92 → 0.95
     - 0.95 → 0.97
     - 0.85 → 0.79
     - 0.99 → 1.01
     - 10.6 / 7.2 / 6.8
   * - seqA
     - 13-16-51
     - 5
     - 002_master_chef_can
     - 2.66
     - 1.7
     -  
     - 0.90 → 0.99
     - 1.02 → 1.04
     - 0.95 → 0.96
     - 0.95 → 0.97
     - 0.87 → 0.90
     - 18.9 / 7.5 / 11.0
   * - seqA
     - 13-16-51
     - 6
     - 071_nine_hole_peg_test
     - 2.55
     - 4.6
     -  
     - 0.89 → 1.00
     - 0.94 → 0.97
     - 0.94 → 0.97
     - 0.64 → 0.73
     - 1.04 → 1.09
     - 27.3 / 7.8 / 16.2
   * - seqA
     - 13-16-51
     - 7
     - 008_pudding_box
     - 4.77
     - 20.3
     - yes
     - 0.78 → 0.92
     - 0.80 → 0.81
     - 1.09 → 1.16
     - 1.15 → 1.17
     - 0.85 → 0.97
     - -3.5 / 8.5 / 11.7
   * - seqA
     - 13-16-51
     - 8
     - 051_large_clamp
     - 4.27
     - 3.2
     - yes
     - 0.84 → 0.96
     - 0.93 → 0.95
     - 0.87 → 0.89
     - 0.99 → 1.00
     - 0.92 → 0.94
     - 10.7 / 13.3 / 14.7
   * - seqA
     - 13-16-51
     - 9
     - 057_racquetball
     - 2.05
     - 44.6
     -  
     - 0.93 → 1.06
     - 0.92 → 0.99
     - 0.96 → 1.02
     - 0.97 → 1.03
     - 0.79 → 0.94
     - 26.7 / 24.4 / 28.3
   * - seqA
     - 13-16-51
     - 10
     - 056_tennis_ball
     - 2.69
     - 0.0
     -  
     - 0.94 → 1.05
     - 0.95 → 1.00
     - 0.97 → 1.03
     - 0.79 → 0.85
     - 0.78 → 0.82
     - 38.8 / 31.9 / 36.4


Missing rendered surface
~~~~~~~~~~~~~~~~~~~~~~~~

Share of the rendered pixels (not hidden by a closer real object) that are not labelled as the instance with a depth reading in the real frame.

.. list-table::
   :header-rows: 1

   * - incidence angle (°)
     - seqC pixels
     - seqC missing
     - seqA pixels
     - seqA missing
     - all pixels
     - all missing
   * - 0–10
     - 1198
     - 0.088
     - 405
     - 0.057
     - 1603
     - 0.080
   * - 10–20
     - 22938
     - 0.063
     - 6270
     - 0.050
     - 29208
     - 0.060
   * - 20–30
     - 36573
     - 0.103
     - 7312
     - 0.103
     - 43885
     - 0.103
   * - 30–40
     - 2086
     - 0.364
     - 2738
     - 0.086
     - 4824
     - 0.206
   * - 40–50
     - 1540
     - 0.338
     - 2674
     - 0.099
     - 4214
     - 0.187
   * - 50–60
     - 1162
     - 0.390
     - 2267
     - 0.102
     - 3429
     - 0.200
   * - 60–70
     - 11493
     - 0.111
     - 2559
     - 0.168
     - 14052
     - 0.121
   * - 70–80
     - 3979
     - 0.366
     - 2330
     - 0.330
     - 6309
     - 0.353
   * - 80–90
     - 1539
     - 0.531
     - 754
     - 0.436
     - 2293
     - 0.500


.. list-table::
   :header-rows: 1

   * - height above the support (mm)
     - seqC pixels
     - seqC missing
     - seqA pixels
     - seqA missing
     - all pixels
     - all missing
   * - 0–5
     - 396
     - 0.783
     - 56
     - 0.750
     - 452
     - 0.779
   * - 5–10
     - 1113
     - 0.605
     - 398
     - 0.520
     - 1511
     - 0.582
   * - 10–15
     - 1091
     - 0.344
     - 197
     - 0.629
     - 1288
     - 0.387
   * - 15–20
     - 1151
     - 0.273
     - 226
     - 0.628
     - 1377
     - 0.331
   * - 20–30
     - 6428
     - 0.431
     - 3557
     - 0.221
     - 9985
     - 0.356
   * - 30–50
     - 28127
     - 0.082
     - 8373
     - 0.145
     - 36500
     - 0.097
   * - 50–80
     - 12079
     - 0.082
     - 4295
     - 0.092
     - 16374
     - 0.084
   * - 80–300
     - 32123
     - 0.089
     - 10207
     - 0.043
     - 42330
     - 0.078


Focal length
~~~~~~~~~~~~

Registration cost (mean over the 32 instances) against the focal length (fx = fy; principal point at the image centre), each instance re-extracted, its table plane refitted and its registration refined from the 570.3 px pose:

.. list-table::
   :header-rows: 1

   * - f (px)
     - 530
     - 540
     - 550
     - 560
     - 570
     - 580
     - 590
     - 600
     - 610
   * - mean cost (mm)
     - 3.037
     - 2.984
     - 3.046
     - 3.161
     - 3.304
     - 3.573
     - 3.931
     - 4.331
     - 4.754
   * - mean distance term (mm)
     - 2.494
     - 2.368
     - 2.277
     - 2.222
     - 2.184
     - 2.254
     - 2.380
     - 2.555
     - 2.724


**Estimate: f = 539.6 px ± 4.2 px** (minimum of the summed cost, parabola through the grid; ± the standard deviation of a bootstrap over the 12 objects, instances of one object resampled together; 95 % interval 534.4–554.0 px). Per-instance minima: median 538.1 px, interquartile range 534.5–543.0 px. From the distance term alone (no free-space term): 568.5 ± 4.3 px.

The sensor model fitted on these frames
~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~

``SensorModel().fit`` on the same frames (30 registrations with a cost <= 5 mm) against the bundled defaults:

.. list-table::
   :header-rows: 1

   * - parameter
     - fitted
     - bundled default
   * - table_band
     - 0.004102
     - 0.0041
   * - table_band_spread
     - 0
     - 0
   * - incidence_angle
     - 90
     - 90
   * - incidence_width
     - 6.301
     - 6.3
   * - dropout
     - 0.01983
     - 0.02
   * - erosion
     - 0.8021
     - 0.8
   * - top_erosion
     - 0.04346
     - 0
   * - far_erosion
     - 0.7845
     - 0
   * - sigma_coef
     - 0.001603
     - 0.0016


How each parameter was measured
~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~

.. list-table::
   :header-rows: 1

   * - parameter
     - fitted value
     - how measured
     - instances
   * - table_band
     - 0.004102
     - per instance whose render reaches its support, the band that gives the render, through the model with the other fitted values and through extract_objects, the real cloud's lowest point (1st percentile of the heights; bisection in 0-4 cm); the median
     - 27
   * - table_band_spread
     - 0
     - set to 0 (the scatter of the per-instance bands is given below)
     - 27
   * - incidence_angle
     - 90
     - maximum-likelihood logistic (with a floor) of missing against incidence angle, interior pixels above a provisional band (the height that best separates missing from present interior pixels below 4 cm, plus its spread and 5 mm)
     - 30
   * - incidence_width
     - 6.301
     - the same fit
     - 30
   * - dropout
     - 0.01983
     - the same fit (its floor)
     - 30
   * - erosion
     - 0.8021
     - missing share beyond the drop-out curve in the 4 outer rings of the rendered silhouette (counted from its sides and top), summed, less the real share of the 4 rings outside it
     - 30
   * - top_erosion
     - 0.04346
     - the same measure for the rings counted from the top of the rendered silhouette (its far rim; pixels nearer to it than to the other sides), less the other sides', less the difference of the real shares just outside
     - 30
   * - far_erosion
     - 0.7845
     - per bin of the depth-step weight 1 − exp(−step / 2 cm) of the far rim's contour pixels (outward direction within 45° of the rendered depth's gradient; step to the real depth just outside the render): the missing share beyond the drop-out curve of its 4 inner rings, summed, less the real share of the 4 rings just outside; the least-squares slope in the weight through the fitted erosion, weighted by pixels
     - 30
   * - sigma_coef
     - 0.001603
     - 1.4826 MAD of real − rendered depth on interior pixels (a plane per instance removed), less the quantisation, / mean z²
     - 30


Per-instance bands (mm, 27 instances): median 4.1, interquartile range 0.0–8.6 (scatter 6.3 mm), 12 at 0 (the render through the model without a band is already no lower than the real cloud). The provisional band of the pixel classification (the rule of the earlier fit, which took it as the band): 10.5 mm.

``SensorModel(far_erosion=1).fit`` on the same frames (the band fitted through the model with the far erosion on): table_band 0.003789, table_band_spread 0, incidence_angle 90, incidence_width 6.301, dropout 0.01983, erosion 0.8021, top_erosion 0.04346, far_erosion 0.7845, sigma_coef 0.001603; the far rim's rings lost per step-weight bin (0.02, 0.39, 0.64, 0.91): -0.97, 1.55, 1.55, 1.50 (385, 63, 75, 715 ring-1 pixels).

