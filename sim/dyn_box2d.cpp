// Thin Box2D 2.4 wrapper for sim/dyn.c; see dyn_box2d.h.
#include "dyn_box2d.h"

#include <box2d/box2d.h>

#include <cmath>
#include <new>
#include <vector>

namespace {

struct Arm {
    b2Body *rotor = nullptr;
    b2Body *arm = nullptr;
    float arm_com_m = 0.0f;
};

b2Body *pivoted_body(b2World *world, b2Body *ground, float mass_kg, float com_m,
                     float inertia_kgm2, float coulomb_nm)
{
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.allowSleep = false;  // a sleeping body would ignore the small torques
    b2Body *body = world->CreateBody(&bd);

    // No fixtures: there is nothing to collide, and the mass is set
    // directly (I about the body origin, which is the pivot).
    b2MassData md;
    md.mass = mass_kg;
    md.center.Set(com_m, 0.0f);
    md.I = inertia_kgm2;
    body->SetMassData(&md);

    b2RevoluteJointDef jd;
    jd.bodyA = ground;
    jd.bodyB = body;
    jd.localAnchorA.Set(0.0f, 0.0f);
    jd.localAnchorB.Set(0.0f, 0.0f);
    jd.referenceAngle = 0.0f;  // joint angle = body angle
    jd.enableMotor = coulomb_nm > 0.0f;
    jd.motorSpeed = 0.0f;
    jd.maxMotorTorque = coulomb_nm;
    world->CreateJoint(&jd);
    return body;
}

void place_arm(const Arm &r, float arm_rad, float arm_rad_s)
{
    r.arm->SetTransform(b2Vec2(0.0f, 0.0f), arm_rad);
    // Box2D's linear velocity is the centre of mass's: ω × r_c.
    r.arm->SetLinearVelocity(b2Vec2(-arm_rad_s * r.arm_com_m * std::sin(arm_rad),
                                    arm_rad_s * r.arm_com_m * std::cos(arm_rad)));
    r.arm->SetAngularVelocity(arm_rad_s);
}

void add_limits(b2Body *arm, float lo, float hi)
{
    for (b2JointEdge *e = arm->GetJointList(); e != nullptr; e = e->next) {
        if (e->joint->GetType() == e_revoluteJoint) {
            b2RevoluteJoint *j = static_cast<b2RevoluteJoint *>(e->joint);
            j->SetLimits(lo, hi);
            j->EnableLimit(true);
        }
    }
}

// Box2D 2.4.1 reads the clock (gettimeofday) seven times per island and
// step for its profile, which cannot be switched off; in a QEMU guest
// without a usable TSC each read is a syscall of over a microsecond, and
// every body pivoted on the static ground would be an island of its own.
// A friction joint of zero force and torque applies no impulse (its
// impulses are clamped to zero), so it changes nothing but ties its two
// bodies into one island.
void tie(b2World *world, b2Body *a, b2Body *b)
{
    b2FrictionJointDef jd;
    jd.Initialize(a, b, b2Vec2(0.0f, 0.0f));
    jd.maxForce = 0.0f;
    jd.maxTorque = 0.0f;
    world->CreateJoint(&jd);
}

b2World *new_world(float gravity_mps2, b2Body **ground)
{
    b2World *w = new b2World(b2Vec2(0.0f, -gravity_mps2));
    w->SetAllowSleeping(false);
    // Nothing collides (no fixtures), so there is nothing to tunnel.
    w->SetContinuousPhysics(false);
    b2BodyDef gd;  // static ground at the origin
    *ground = w->CreateBody(&gd);
    return w;
}

}  // namespace

// The rotors' joints have one working row each, the dry friction: a rotor
// is pivoted at its centre of mass with nothing pulling on it, so its point
// constraint holds by construction and it has no stops.  One Gauss-Seidel
// pass solves a single row exactly (further passes only re-solve rounding)
// and there is no position error to correct, so the rotors take one
// velocity iteration and no position iteration; the configured counts are
// for the arms, whose friction, stops and pivot (off their centre of mass)
// are coupled.
struct hx_b2_arms {
    b2World *rotors = nullptr;
    b2World *arms = nullptr;
    std::vector<Arm> arm;
    int velocity_iterations;
    int position_iterations;
};

extern "C" hx_b2_arms *hx_b2_arms_create(const hx_b2_arm_def *defs, int n_arms,
                                         float gravity_mps2, int velocity_iterations,
                                         int position_iterations)
{
    hx_b2_arms *a = nullptr;
    try {
        a = new hx_b2_arms;
        a->velocity_iterations = velocity_iterations;
        a->position_iterations = position_iterations;
        a->arm.resize(static_cast<size_t>(n_arms));
        b2Body *rotor_ground, *arm_ground;
        // the rotors' centres of mass are on their axes: gravity does nothing
        a->rotors = new_world(0.0f, &rotor_ground);
        a->arms = new_world(gravity_mps2, &arm_ground);
        for (int i = 0; i < n_arms; i++) {
            const hx_b2_arm_def &d = defs[i];
            Arm &r = a->arm[static_cast<size_t>(i)];
            // The rotor's mass only loads its bearing; 1 kg keeps Box2D's
            // point constraint well conditioned.
            r.rotor = pivoted_body(a->rotors, rotor_ground, 1.0f, 0.0f, d.rotor_inertia_kgm2,
                                   d.rotor_coulomb_nm);
            r.arm = pivoted_body(a->arms, arm_ground, d.arm_mass_kg, d.arm_com_m,
                                 d.arm_inertia_kgm2, d.arm_coulomb_nm);
            add_limits(r.arm, d.theta_min_rad, d.theta_max_rad);
            r.arm_com_m = d.arm_com_m;
            if (i > 0) {
                const Arm &prev = a->arm[static_cast<size_t>(i - 1)];
                tie(a->rotors, prev.rotor, r.rotor);
                tie(a->arms, prev.arm, r.arm);
            }
        }
    } catch (const std::bad_alloc &) {
        hx_b2_arms_destroy(a);
        return nullptr;
    }
    return a;
}

extern "C" void hx_b2_arms_destroy(hx_b2_arms *arms)
{
    if (arms == nullptr)
        return;
    delete arms->rotors;  // each world owns its bodies and joints
    delete arms->arms;
    delete arms;
}

extern "C" void hx_b2_arms_place(hx_b2_arms *arms, int i, float rotor_rad, float rotor_rad_s,
                                 float arm_rad, float arm_rad_s)
{
    const Arm &r = arms->arm[static_cast<size_t>(i)];
    r.rotor->SetTransform(b2Vec2(0.0f, 0.0f), rotor_rad);
    r.rotor->SetLinearVelocity(b2Vec2(0.0f, 0.0f));
    r.rotor->SetAngularVelocity(rotor_rad_s);
    place_arm(r, arm_rad, arm_rad_s);
}

extern "C" void hx_b2_arms_stop(hx_b2_arms *arms, int i, float arm_rad)
{
    place_arm(arms->arm[static_cast<size_t>(i)], arm_rad, 0.0f);
}

extern "C" void hx_b2_arms_torque(hx_b2_arms *arms, int i, float rotor_nm, float arm_nm)
{
    Arm &r = arms->arm[static_cast<size_t>(i)];
    r.rotor->ApplyTorque(rotor_nm, true);
    r.arm->ApplyTorque(arm_nm, true);
}

extern "C" void hx_b2_arms_step(hx_b2_arms *arms, float h_s)
{
    arms->rotors->Step(h_s, 1, 0);
    arms->arms->Step(h_s, arms->velocity_iterations, arms->position_iterations);
}

extern "C" void hx_b2_arms_read(const hx_b2_arms *arms, int i, float *rotor_rad,
                                float *rotor_rad_s, float *arm_rad, float *arm_rad_s)
{
    const Arm &r = arms->arm[static_cast<size_t>(i)];
    *rotor_rad = r.rotor->GetAngle();
    *rotor_rad_s = r.rotor->GetAngularVelocity();
    *arm_rad = r.arm->GetAngle();
    *arm_rad_s = r.arm->GetAngularVelocity();
}
