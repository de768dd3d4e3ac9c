#include "fem/quasi_static_problem.templates.h"

template class meniscus::fem::QuasiStaticProblem<2>;
