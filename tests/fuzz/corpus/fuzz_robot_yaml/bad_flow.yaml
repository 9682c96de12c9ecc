{geometry: {a: 1, b: [1, 2]}, inertia: 3, limits: {q_min: [1,2,3,4,5]}}
