*KEYWORD
*TITLE
neckopt starter: a head-like mass on a neck spring and damper, base on a sled pulse
$ The values neckopt varies are *PARAMETER cards: each run's copy of this deck has them
$ rewritten by name (the study's parameters kspr and cdamp); the cards below refer to them as
$ &kspr and &cdamp.  Fixed 10-column fields: type and name in one field, the value in the next.
*PARAMETER
$#    name     value      name     value
R kspr       20000.0R cdamp         60.0
*PARAMETER
R mhead          4.5
*CONTROL_TERMINATION
$#  endtim
      0.15
*CONTROL_TIMESTEP
$#      dt
    1.0e-5
*DATABASE_NODOUT
$#      dt
    1.0e-3
*NODE
$#   nid               x               y               z
       1             0.0             0.0             0.0
*ELEMENT_MASS
$#   eid     nid      mass
       1       1    &mhead
*MAT_SPRING_ELASTIC
$#   mid         k
       1     &kspr
*MAT_DAMPER_VISCOUS
$#   mid        dc
       2    &cdamp
*DEFINE_CURVE
$#  lcid
       1
$#     t         a
       0.0       0.0
      0.05     -40.0
       0.1       0.0
       1.0       0.0
*END
