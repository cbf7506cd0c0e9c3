Real, rendered and modelled pixels of a few instances (depth in colour; in the last column, grey: rendered and real, red: rendered but not in the real annotation with depth, blue: real only):

.. image:: ../benchmarks/results/sim2real.png
   :alt: real against rendered pixels of four instances


Written by ``benchmarks/bench_sim2real.py`` (numbers of one run; 32 instances of 8 frames, two sequences: cuboid seqC, mixed seqA; bundled meshes; OCID intrinsics fx = fy = 570.3 px unless said; 131 s).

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
   * - render
     - seqC
     - 22
     - 0.852
     - 0.966
     - 0.961
     - 1.052
     - 0.882
     - 11.1 / 7.4
   * - render
     - seqA
     - 10
     - 0.910
     - 0.945
     - 0.972
     - 0.914
     - 0.920
     - 22.6 / 10.9
   * - render
     - all
     - 32
     - 0.870
     - 0.959
     - 0.965
     - 1.007
     - 0.894
     - 11.8 / 7.5
   * - DepthNoise(70°, 0.5)
     - seqC
     - 22
     - 0.957
     - 0.981
     - 0.997
     - 1.629
     - 0.970
     - 11.1 / 19.7
   * - DepthNoise(70°, 0.5)
     - seqA
     - 10
     - 1.074
     - 0.980
     - 1.022
     - 1.072
     - 1.040
     - 22.6 / 27.5
   * - DepthNoise(70°, 0.5)
     - all
     - 32
     - 0.992
     - 0.980
     - 1.004
     - 1.429
     - 0.992
     - 11.8 / 22.8
   * - SensorModel()
     - seqC
     - 22
     - 0.949
     - 0.980
     - 0.989
     - 1.230
     - 0.986
     - 11.1 / 15.6
   * - SensorModel()
     - seqA
     - 10
     - 1.025
     - 0.974
     - 1.003
     - 0.948
     - 0.983
     - 22.6 / 18.9
   * - SensorModel()
     - all
     - 32
     - 0.972
     - 0.979
     - 0.993
     - 1.134
     - 0.985
     - 11.8 / 15.9


Within 5 % of 1 after the model: n_points yes, extent_long yes, extent_short yes, extent_up no, depth_range yes.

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
     - 1.03 → 1.06
     - 0.99 → 1.06
     - 8.1 / 7.5 / 13.5
   * - seqC
     - 13-39-23
     - 3
     - 036_wood_block
     - 3.03
     - 0.0
     -  
     - 0.92 → 0.99
     - 0.96 → 0.98
     - 0.97 → 0.99
     - 1.02 → 1.06
     - 0.99 → 1.06
     - 8.2 / 7.4 / 13.5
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
     - 0.94 → 1.12
     - 0.86 → 0.97
     - 15.2 / 7.7 / 17.0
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
     - 1.02 → 1.05
     - 1.00 → 1.08
     - 7.7 / 6.8 / 12.1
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
     - 0.86 → 1.01
     - 0.86 → 0.97
     - 17.3 / 7.2 / 16.3
   * - seqC
     - 13-39-48
     - 5
     - 077_rubiks_cube
     - 2.48
     - 83.8
     -  
     - 0.87 → 1.01
     - 0.97 → 1.00
     - 0.98 → 1.02
     - 0.92 → 1.10
     - 0.89 → 1.11
     - 11.0 / 3.9 / 15.6
   * - seqC
     - 13-40-48
     - 3
     - 036_wood_block
     - 2.99
     - 0.0
     -  
     - 0.92 → 1.04
     - 0.97 → 0.98
     - 0.97 → 0.98
     - 1.02 → 1.20
     - 1.00 → 1.25
     - 8.6 / 7.4 / 23.2
   * - seqC
     - 13-40-48
     - 4
     - 071_nine_hole_peg_test
     - 2.97
     - 3.0
     -  
     - 0.91 → 1.00
     - 0.95 → 0.98
     - 0.95 → 0.97
     - 1.15 → 1.73
     - 0.85 → 0.97
     - 15.9 / 7.2 / 22.5
   * - seqC
     - 13-40-48
     - 5
     - 077_rubiks_cube
     - 2.36
     - 83.5
     -  
     - 0.86 → 0.97
     - 0.98 → 0.99
     - 1.02 → 1.05
     - 0.92 → 0.94
     - 0.90 → 0.93
     - 11.2 / 4.3 / 8.3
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
     - 0.95 → 0.99
     - 0.80 → 0.86
     - 13.7 / 9.4 / 15.6
   * - seqC
     - 13-40-48
     - 7
     - 009_gelatin_box
     - 8.11
     - 86.1
     -  
     - 0.42 → 0.47
     - 0.95 → 0.96
     - 0.58 → 0.60
     - 1.95 → 2.73
     - 0.95 → 0.93
     - -5.2 / 9.1 / 17.7
   * - seqC
     - 13-41-08
     - 3
     - 036_wood_block
     - 2.95
     - 0.0
     -  
     - 0.92 → 1.07
     - 0.97 → 0.98
     - 0.98 → 0.99
     - 1.01 → 1.42
     - 1.00 → 1.53
     - 9.2 / 7.4 / 33.9
   * - seqC
     - 13-41-08
     - 4
     - 071_nine_hole_peg_test
     - 2.70
     - 3.4
     -  
     - 0.91 → 0.99
     - 0.97 → 0.98
     - 0.97 → 0.99
     - 0.99 → 1.06
     - 0.98 → 0.97
     - 19.3 / 6.5 / 12.9
   * - seqC
     - 13-41-08
     - 5
     - 077_rubiks_cube
     - 2.33
     - 83.7
     -  
     - 0.87 → 0.95
     - 1.00 → 1.00
     - 1.03 → 1.05
     - 0.93 → 0.95
     - 0.87 → 0.91
     - 10.2 / 4.2 / 8.3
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
     - 0.94 → 0.96
     - 0.78 → 0.86
     - 14.4 / 9.5 / 13.4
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
     - 1.96 → 2.20
     - 0.96 → 0.95
     - -6.0 / 9.2 / 14.0
   * - seqC
     - 13-41-35
     - 3
     - 036_wood_block
     - 2.96
     - 0.0
     -  
     - 0.92 → 1.01
     - 0.97 → 0.98
     - 0.98 → 0.99
     - 1.01 → 1.02
     - 1.00 → 1.06
     - 8.8 / 7.3 / 11.4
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
     - 1.58 → 3.75
     - 1.02 → 0.98
     - 17.0 / 16.7 / 34.8
   * - seqC
     - 13-41-35
     - 5
     - 077_rubiks_cube
     - 2.41
     - 83.8
     -  
     - 0.86 → 1.00
     - 0.98 → 0.99
     - 1.02 → 1.06
     - 0.93 → 1.11
     - 0.90 → 1.08
     - 9.8 / 3.7 / 15.3
   * - seqC
     - 13-41-35
     - 6
     - 004_sugar_box
     - 3.97
     - 0.0
     -  
     - 0.96 → 1.11
     - 0.97 → 0.97
     - 1.13 → 1.19
     - 0.96 → 1.04
     - 0.79 → 0.86
     - 12.4 / 9.3 / 18.1
   * - seqC
     - 13-41-35
     - 7
     - 009_gelatin_box
     - 2.70
     - 43.0
     -  
     - 0.92 → 1.09
     - 0.99 → 1.00
     - 1.25 → 1.33
     - 0.63 → 0.76
     - 0.65 → 0.84
     - 34.7 / 5.1 / 19.7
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
     - 0.93 → 0.86
     - 1.00 → 1.00
     - 9.7 / 7.5 / 7.1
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
     - 10.6 / 7.2 / 6.9
   * - seqA
     - 13-16-51
     - 5
     - 002_master_chef_can
     - 2.64
     - 1.7
     -  
     - 0.90 → 1.00
     - 0.98 → 0.99
     - 1.01 → 1.02
     - 0.95 → 1.04
     - 0.86 → 0.98
     - 18.9 / 7.4 / 20.8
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
     - 0.64 → 0.75
     - 1.04 → 1.09
     - 27.3 / 7.8 / 16.9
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
     - 44.9
     -  
     - 0.93 → 1.06
     - 0.91 → 0.98
     - 0.96 → 1.00
     - 0.99 → 1.03
     - 0.80 → 0.94
     - 26.4 / 24.7 / 28.1
   * - seqA
     - 13-16-51
     - 10
     - 056_tennis_ball
     - 2.68
     - 0.0
     -  
     - 0.94 → 1.06
     - 1.01 → 1.06
     - 0.94 → 0.97
     - 0.80 → 0.88
     - 0.81 → 0.82
     - 38.8 / 32.3 / 37.2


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
     - 383
     - 0.042
     - 1581
     - 0.077
   * - 10–20
     - 22936
     - 0.063
     - 6307
     - 0.051
     - 29243
     - 0.060
   * - 20–30
     - 36574
     - 0.103
     - 7342
     - 0.101
     - 43916
     - 0.103
   * - 30–40
     - 2086
     - 0.364
     - 2698
     - 0.090
     - 4784
     - 0.210
   * - 40–50
     - 1540
     - 0.338
     - 2645
     - 0.102
     - 4185
     - 0.189
   * - 50–60
     - 1162
     - 0.391
     - 2236
     - 0.099
     - 3398
     - 0.199
   * - 60–70
     - 11497
     - 0.111
     - 2556
     - 0.159
     - 14053
     - 0.120
   * - 70–80
     - 3974
     - 0.365
     - 2373
     - 0.327
     - 6347
     - 0.351
   * - 80–90
     - 1539
     - 0.532
     - 766
     - 0.448
     - 2305
     - 0.504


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
     - 395
     - 0.785
     - 58
     - 0.759
     - 453
     - 0.781
   * - 5–10
     - 1114
     - 0.604
     - 395
     - 0.516
     - 1509
     - 0.581
   * - 10–15
     - 1090
     - 0.344
     - 197
     - 0.629
     - 1287
     - 0.388
   * - 15–20
     - 1151
     - 0.273
     - 226
     - 0.633
     - 1377
     - 0.332
   * - 20–30
     - 6430
     - 0.431
     - 3559
     - 0.220
     - 9989
     - 0.356
   * - 30–50
     - 28124
     - 0.082
     - 8377
     - 0.144
     - 36501
     - 0.097
   * - 50–80
     - 12079
     - 0.082
     - 4287
     - 0.092
     - 16366
     - 0.085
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
     - 2.985
     - 3.044
     - 3.161
     - 3.303
     - 3.574
     - 3.931
     - 4.332
     - 4.754
   * - mean distance term (mm)
     - 2.493
     - 2.367
     - 2.276
     - 2.221
     - 2.184
     - 2.255
     - 2.380
     - 2.554
     - 2.723


**Estimate: f = 539.7 px ± 4.3 px** (minimum of the summed cost, parabola through the grid; ± the standard deviation of a bootstrap over the 12 objects, instances of one object resampled together; 95 % interval 534.3–553.2 px). Per-instance minima: median 538.1 px, interquartile range 534.5–543.2 px. From the distance term alone (no free-space term): 568.5 ± 4.4 px.

The sensor model fitted on these frames
~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~

``SensorModel().fit`` on the same frames (30 registrations with a cost <= 5 mm) against the bundled defaults:

.. list-table::
   :header-rows: 1

   * - parameter
     - fitted
     - bundled default
   * - table_band
     - 0.0105
     - 0.0105
   * - table_band_spread
     - 0.005745
     - 0.0057
   * - incidence_angle
     - 90
     - 90
   * - incidence_width
     - 6.33
     - 6.3
   * - dropout
     - 0.01984
     - 0.02
   * - erosion
     - 0.8002
     - 0.8
   * - sigma_coef
     - 0.001602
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
     - 0.0105
     - per instance, the height above the support that best separates missing from present interior pixels (fewest misclassified) below 4 cm; the median
     - 27
   * - table_band_spread
     - 0.005745
     - the interquartile range of those per-instance heights / 1.349
     - 27
   * - incidence_angle
     - 90
     - maximum-likelihood logistic (with a floor) of missing against incidence angle, interior pixels above the band
     - 30
   * - incidence_width
     - 6.33
     - the same fit
     - 30
   * - dropout
     - 0.01984
     - the same fit (its floor)
     - 30
   * - erosion
     - 0.8002
     - missing share beyond the drop-out curve in the 4 outer rings of the rendered silhouette, summed, less the real share of the 4 rings outside it
     - 30
   * - sigma_coef
     - 0.001602
     - 1.4826 MAD of real − rendered depth on interior pixels (a plane per instance removed), less the quantisation, / mean z²
     - 30


