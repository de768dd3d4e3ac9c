# Sourced by the load-balancing tests: make_case PRM OUTDIR prints the case, a coupled biaxial of
# 1 x 8 Q1 elements (32 DEM cells of 150 grains), the top half wet (w = 1 %, its cells run the
# capillary code and cost more), 3 load steps, checkpoints after every step, and a balance check
# after every step that repartitions whatever the imbalance (threshold 1).
make_case() {
  sed -e "s|OUTDIR|$2|" -e 's/cells high         = 1/cells high         = 8/' \
      -e 's/set water content = 0/set water content = 0.01*(y > 0.05)/' \
      -e 's/initial step = 1/initial step = 0.6666666666667/' -e 's/maximum step = 1/maximum step = 0.6666666666667/' \
      -e 's/final axial strain = 0.004/final axial strain = 0.006/' "$1"
  printf 'set checkpoint interval = 1\nset load balancing interval = 1\nset load balancing threshold = 1.0\n'
}
