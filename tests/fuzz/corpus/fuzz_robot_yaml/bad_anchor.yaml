geometry: &g {a: 1}
inertia: *g
limits: *g
