// Linear search (ray marching): fixed steps from the top of the slab to the first sample on or
// below the surface (Policarpo, Oliveira, Comba 2005; McGuire & McGuire 2005). Safe only when a
// step is no wider than the thinnest feature; misses thinner ones.
// The entry sample (t = 0) is tested too: where H = 1 the ray touches the surface there.
Bracket linearSearch(ReliefRay ray, int steps) {
    float dt = 1.0 / float(steps);
    Bracket b = Bracket(1.0 - dt, 1.0);
    for (int i = 0; i <= steps; i++) {
        float t = float(i) * dt;
        if (rayGap(ray, t) >= 0.0) {
            b = Bracket(max(t - dt, 0.0), t);
            break;
        }
    }
    return b;
}
