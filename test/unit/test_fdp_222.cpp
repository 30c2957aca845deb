// SPDX-License-Identifier: BSD-3-Clause
// 2-2-2 forward displacement (thesis 2.2.6, Table 2.4): every real assembly mode from the
// degree-16 eliminant (geometry/three_curves.hpp). Checked against an independent
// solver: Levenberg-Marquardt (newton_fdp) from hundreds of random starts must find no mode
// that fdp() missed, and every fdp() mode must satisfy the loop equations with the sensed
// joints untouched. Random designs with revolute and prismatic unsensed joints.

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/newton.hpp"
#include "parakin/model/builtin.hpp"
#include "support/designs.hpp"

namespace parakin {
namespace {

using namespace parakin::test;

/// The 27 patterns with one unsensed joint per branch.
std::vector<Sensed> patterns_222() {
  std::vector<Sensed> out;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c) {
        Sensed s = all_sensed();
        s[0][a] = s[1][b] = s[2][c] = false;
        out.push_back(s);
      }
  return out;
}

double point_distance(const Points& a, const Points& b) {
  double d = 0;
  for (int i = 0; i < 3; ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

struct Checked {
  int modes = 0, newton_found = 0, newton_missed = 0, degenerate = 0;
};

/// fdp() on one configuration: the truth is a mode, every mode closes the loop, and every
/// mode a multi-start Newton finds is among them.
Checked check(const Model<double>& m, const Data<double>& d, const Configuration& cfg, const Sensed& s,
              std::mt19937& rng, int starts, const std::string& what) {
  Checked out;
  FdpResult<double> r;
  FdpOptions<double> opt;
  opt.apply_joint_limits = false;
  fdp(m, d, cfg.q, s, r, opt);
  EXPECT_EQ(r.sensing_case, SensingCase::s222) << what;
  if (r.degenerate) {
    ++out.degenerate;  // a branch near its singularity: modes may merge, so no completeness check
    return out;
  }
  out.modes = int(r.solutions.size());
  EXPECT_LE(out.modes, 16) << what;
  bool truth = false;
  for (const FdpSolution<double>& sol : r.solutions) {
    truth = truth || point_distance(sol.points, cfg.p) < 1e-7 * d.length_scale;
    EXPECT_LT(sol.residual, 1e-9 * d.length_scale) << what;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (s[i][j]) {
          EXPECT_EQ(sol.joints[i][j], cfg.q[i][j]) << what;
        }
    const Points p = branch_ends(m, d, sol.joints);
    EXPECT_LT(point_distance(p, sol.points), 1e-9 * d.length_scale) << what;
  }
  EXPECT_TRUE(truth) << what << ": the true assembly is not among " << out.modes << " modes";

  NewtonOptions nopt;
  nopt.apply_limits = false;
  nopt.max_iterations = 60;
  std::vector<Points> found;
  for (int n = 0; n < starts; ++n) {
    Joints<double> q0 = cfg.q;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (!s[i][j])
          q0[i][j] = m.branches[i].joints[j].type == JointType::revolute ? uniform(rng, -3.14159, 3.14159)
                                                                         : uniform(rng, -3.0, 3.0);
    FdpSolution<double> sol;
    if (!newton_fdp(m, d, q0, s, sol, nopt) || sol.residual > 1e-10 * d.length_scale) continue;
    bool seen = false;
    for (const Points& f : found) seen = seen || point_distance(f, sol.points) < 1e-6 * d.length_scale;
    if (seen) continue;
    found.push_back(sol.points);
    bool in_fdp = false;
    for (const FdpSolution<double>& mode : r.solutions)
      in_fdp = in_fdp || point_distance(mode.points, sol.points) < 1e-6 * d.length_scale;
    ++out.newton_found;
    if (!in_fdp) {
      ++out.newton_missed;
      ADD_FAILURE() << what << ": Newton found a mode fdp() missed (fdp has " << out.modes << ")";
    }
  }
  return out;
}

TEST(Fdp222, ThesisExampleEveryPatternAgainstMultiStartNewton) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  Configuration cfg;
  cfg.q = thesis_test_joints();
  cfg.p = branch_ends(m, d, cfg.q);
  std::mt19937 rng(222);
  int total = 0, newton = 0;
  for (const Sensed& s : patterns_222()) {
    const Checked c = check(m, d, cfg, s, rng, 300, unsensed_name(s));
    total += c.modes;
    newton += c.newton_found;
  }
  EXPECT_GE(total, 27 * 2);  // at least the true mode and, generically, a reflection of it
  std::printf("example, 27 patterns: %d modes in all, multi-start Newton found %d\n", total, newton);
}

// rsi-nominal, joints 2 and 3 of each branch sensed: eight modes, two of them 7e-5 rad apart
// in joint 1 of branch A, so that the eliminant has two roots that close together in its
// variable (the angle on A's circle) and its companion matrix gives them as a complex pair.
TEST(Fdp222, RsiNominalModesCloseInTheEliminantAreAllFound) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  Configuration cfg;
  const double sensed[3][2] = {{-1.5994722412002966, 2.1372582345417532},
                               {-2.563378560269099, 1.8349734882315394},
                               {-1.8269796676123993, 1.3801158416632129}};
  Sensed s = all_sensed();
  for (int i = 0; i < 3; ++i) {
    cfg.q[i] = Vec3(0, sensed[i][0], sensed[i][1]);
    s[i][0] = false;
  }
  FdpResult<double> r;
  FdpOptions<double> opt;
  opt.apply_joint_limits = false;
  fdp(m, d, cfg.q, s, r, opt);
  ASSERT_EQ(r.status, FdpStatus::ok);
  EXPECT_EQ(r.solutions.size(), 8u);
  EXPECT_FALSE(r.degenerate);
  int close_in_a = 0;
  for (std::size_t a = 0; a < r.solutions.size(); ++a)
    for (std::size_t b = a + 1; b < r.solutions.size(); ++b)
      close_in_a += std::abs(wrap_angle(r.solutions[a].joints[0][0] - r.solutions[b].joints[0][0])) < 1e-4;
  EXPECT_EQ(close_in_a, 2);  // two such pairs
  // Each mode cfg.q of the first found, as the truth: every mode found by multi-start Newton is listed.
  cfg.q = r.solutions[0].joints;
  cfg.p = r.solutions[0].points;
  std::mt19937 rng(18);
  const Checked c = check(m, d, cfg, s, rng, 2000, "rsi-nominal 1-1-1");
  EXPECT_EQ(c.newton_found, 8);
  EXPECT_EQ(c.newton_missed, 0);
}

// Designs where the eliminant in branch A's curve is ill-conditioned: its real roots are
// rough to 1e-3 rad or more (an end's circle nearly about another end, so that its points
// barely depend on A's; or roots crowding), and the pairs found from them lie outside the
// refinement's reach of some modes. Recorded by eval_fdp_round_trip --print-misses (seed 1;
// case seeds 110: revolute, 111: with prismatic joints): per branch its joints {type, theta,
// d, a, alpha, beta, lower, upper}, base {phi, r_b, z_b, alpha_b}, centre_3, attachment_P and
// joint values; then the unsensed pattern.
constexpr double kInf = std::numeric_limits<double>::infinity();

struct RecordedBranch {
  double joints[3][8];
  double base[4], centre[3], attachment[3], q[3];
};

struct Recorded {
  RecordedBranch branch[3];
  const char* unsensed;
};

const Recorded kIllConditioned[] = {
    // eval_fdp_round_trip case seed 110, pose 7411, unsensed 1-1-3
    {{{{{0, 1.2351662348324943, 0.47934684805091798, 0.95857535540217209, -0.54614192929585759, 0, -kInf, kInf},
        {0, -0.46566741529292432, -0.61527858966942861, 1.7569941968410625, -0.40090087926543649, 0, -kInf, kInf},
        {0, -2.873883220606658, 0, 2.469049508705115, 0.20527435578152214, -0.21998736147659495, -kInf, kInf}},
       {0.95798371884578692, -2.3043474656130591, 1.6321567507702925, 2.4574942768663144},
       {-1.1636025691019327, -1.1091460180740966, 1.5426739345815796},
       {0.62354217200427176, -1.0287884187570966, -0.88889269232940726},
       {1.9381775278971656, 1.4874076253136703, 1.5450561541706618}},
      {{{0, -3.0420864460275725, -0.45675623031046531, 0.48833958205943162, 0, 0, -kInf, kInf},
        {0, 2.4020479677947861, -0.75360173495122595, 0.57272996516557484, 2.6028445492464565, 0, -kInf, kInf},
        {0, -0.07010674045973353, -0.0441742077365751, 0.37216698365313805, 1.8837605395781143, 0, -kInf, kInf}},
       {-1.5883108256379463, 0.1613302144198, 0.68932271111290566, -2.3027281574328358},
       {-1.7942933094945164, 0.55366244928208019, 0.64885961226476074},
       {0.54066412056997759, 0.65880180724027904, -0.32821229690034626},
       {-1.9117022615521362, -2.4752288204348778, -0.78032178040237277}},
      {{{0, 1.6655399759785903, -0.77048841158677361, 1.8829302442722087, 3.0242992748646182, 0, -kInf, kInf},
        {0, 2.5746583069481144, 0.30910092105016007, 1.0800579134859074, 1.9246485910971609, 0, -kInf, kInf},
        {0, -2.6068864116063639, 0, 1.4843865598443771, 0.076434719084835678, -0.17624211641935933, -kInf, kInf}},
       {0.63109030341521954, 5.4364066645829681, -3.3906570905568727, 1.0826532993787472},
       {1.0326366893096572, -1.0183499153254754, -0.25125351769048826},
       {-1.6822750142278788, -1.9285777947223066, 0.75656215276186467},
       {-1.9466042507097865, 2.1978312400006983, 2.3269676480447554}}},
     "1-1-3"},
    // eval_fdp_round_trip case seed 110, pose 8463, unsensed 1-1-3
    {{{{{0, -0.25846356718073382, 0.43565165996246979, 2.1402882929000073, -2.170844959659882, 0, -kInf, kInf},
        {0, -2.5314483959295595, 0.1451895603196689, 2.0915494830219639, 1.2477465168470419, 0, -kInf, kInf},
        {0, 1.2902191637803, 0.20808133842105847, 1.5095044600291159, 2.6340666772578478, 0, -kInf, kInf}},
       {2.0534754943492715, -0.27079527689511529, 4.8393035417311756, -1.0296336782258653},
       {-0.32946553091275815, 0.11914485749789687, 1.7091289508664704},
       {-0.93765714460472238, -0.86666269485545588, -0.79434455959819694},
       {2.0464164154309037, 2.4113900704654663, 0.1145251799691831}},
      {{{0, -1.4631062416953602, -0.31436324405043115, 1.7527707928112501, -0.87969383899920528, 0, -kInf, kInf},
        {0, -2.2408839814002208, -0.84369146189149202, 1.2043774808106338, 0.42659755924425324, 0, -kInf, kInf},
        {0, -1.5780577369431648, 0.884717713742738, 0.95789626380455983, 2.2640786665628214, 0, -kInf, kInf}},
       {-2.7695266537274059, -1.2712207974455447, -2.4166495724018744, -0.41557370265179605},
       {-0.42775042293019017, 0.052932348113449532, -0.71892951077739597},
       {0.97527864318607538, 0.40333782921967165, 0.087165397588596649},
       {-0.52928630039665103, 0.91208460716422479, -0.2415210650502857}},
      {{{0, 0.76949514529830321, -0.21576922837658263, 0.34391922215180021, 2.0385512777761408, 0, -kInf, kInf},
        {0, -1.0102107323305383, 0.55592783067978147, 2.1243602442356115, 1.5707963267948966, 0, -kInf, kInf},
        {0, -2.7950650051741723, 0, 0.42800820405637308, 0.2210123776836192, -0.03339215167324977, -kInf, kInf}},
       {-0.64108005101795129, -0.67807271685727311, 2.3413334539011386, -0.33495677196175189},
       {-0.85407696555451451, 0.58818427309402066, 0.79356205666056656},
       {-0.63812101387585862, 0.13519568815291017, 0.99471832624211487},
       {-0.88832332909076017, -0.030025701810955763, -2.9809193742492588}}},
     "1-1-3"},
    // eval_fdp_round_trip case seed 110, pose 45752, unsensed 2-3-2
    {{{{{0, 1.7742528391920862, -0.14362262481543786, 0.94413821449701496, 1.6305546670551321, 0, -kInf, kInf},
        {0, -0.43334871530919772, 0.15658473381062965, 2.1818477039716178, -0.77137501750673598, 0, -kInf, kInf},
        {0, -3.0979077741319463, 0.27296420592612303, 1.086352356976672, -3.035851257796776, 0, -kInf, kInf}},
       {2.3225308536333147, 4.9113363217085526, -1.3209004317315953, -1.117437086383644},
       {2.2855685922196756, -0.93938693105959903, -0.68507604456231419},
       {-1.3071772567993976, 0.029346079148331317, -0.6867512619298195},
       {-1.9680773733245447, 0.79267994809887954, 2.6560773316008479}},
      {{{0, 2.3456897952335716, 0, 1.8714644762347474, 0.071238769903545107, -0.01340588223263911, -kInf, kInf},
        {0, -1.6294048816222146, 0.023385620441116473, 0.65025927920171833, 3.0201958363535377, 0, -kInf, kInf},
        {0, 2.1370218123735478, 0.60827704507866165, 1.979460267306713, -0.35914836643530013, 0, -kInf, kInf}},
       {-0.27200616299424141, 0.11593633417779603, 0.46417517634698213, 2.4030338989855942},
       {-0.42617972952212047, -0.576762830485121, 0.71642554366784172},
       {-1.69266792100156, -0.30307711398773374, 0.92504507695808624},
       {0.10183086522268692, -0.78337755638731288, -1.5880088650230852}},
      {{{0, -1.3749809320888089, -0.27391001592344755, 2.3996288693636472, 1.5707963267948966, 0, -kInf, kInf},
        {0, 1.0236318619941018, 0.56951047846876657, 2.368254195486247, -0.93982791158430956, 0, -kInf, kInf},
        {0, 1.0177853913335211, 0.51175848997199624, 1.0370117163940684, 1.3173149474550421, 0, -kInf, kInf}},
       {2.0084695825111689, -1.4406206096057543, 4.5880889095834885, 0.7687245750936329},
       {0.10746219142242976, 1.2665303970894188, 0.94560832472414436},
       {0.22957707911761061, 0.61989169840822811, -0.99612756125301316},
       {0.92562696096834518, 2.381036549749278, 1.3851333213321704}}},
     "2-3-2"},
    // eval_fdp_round_trip case seed 110, pose 72729, unsensed 2-1-2
    {{{{{0, -1.0913015441187666, 0, 0.56338514432958875, 0.11041872618480097, 0.23446482272097274, -kInf, kInf},
        {0, -2.5988321713085996, -0.61385037281225507, 1.7967699859395925, -0.12337685135740095, 0, -kInf, kInf},
        {0, 0.4309997604814626, -0.32032765237590577, 2.4843566616669128, -2.3120054431064743, 0, -kInf, kInf}},
       {-2.8978358058451081, -1.4556372733992904, 4.9416406920815064, -1.4811847585072997},
       {1.4328308633351832, -0.049467735391825453, -0.27812824458992108},
       {1.671179382945903, -1.0190630443257298, -0.44229847419366541},
       {-1.30728470208922, 0.72818620837581483, -1.465944111693688}},
      {{{0, -0.52803242062019828, -0.16540366648887783, 0.59345919161899308, -2.0454829751626225, 0, -kInf, kInf},
        {0, -1.9408690837302101, -0.29234695386425003, 0.99391760744786573, -3.0347796866090033, 0, -kInf, kInf},
        {0, -2.7683936523285473, -0.46029127552391347, 1.5265625152152003, 2.4533582109824286, 0, -kInf, kInf}},
       {-1.9413757598117711, -2.3761364223564239, 1.9438293388358066, 1.9092173627524627},
       {-0.55104656301708088, 0.61514270960031325, -0.45057607741011252},
       {-1.0517979437875691, -0.34354052236620403, 0.4203414484576915},
       {-1.0867996355587271, 2.0038996066497639, 2.5187578045748946}},
      {{{0, 1.5702518516411876, -0.068068865350209506, 1.650565286273048, 1.2721694365925611, 0, -kInf, kInf},
        {0, 1.0561022046057289, -0.98794202149463006, 1.3420745234097571, 0.017856211693424662, 0, -kInf, kInf},
        {0, -0.88983505962566589, -0.49633541679296533, 1.7801066909592982, 1.2875104068973302, 0, -kInf, kInf}},
       {0.49807424346507023, 1.7166060538097909, 1.9028014674254878, 1.559280568475411},
       {-1.6128797302446809, 0.60738277470209179, -2.0352947336540281},
       {0.56287808653747229, 1.5472803086717115, 0.72199051985051788},
       {3.0132022021505946, 0.64506589656559044, -2.768961963371952}}},
     "2-1-2"},
    // eval_fdp_round_trip case seed 110, pose 95895, unsensed 2-3-3
    {{{{{0, -0.70967718118084733, -0.23234445283686345, 0.39843159185316335, -1.5707963267948966, 0, -kInf, kInf},
        {0, 2.1228405185063259, 0.23343470418430945, 2.2395739627400957, 0, 0, -kInf, kInf},
        {0, 2.4527473954921577, 0.05134904227152326, 1.2990781177311335, 2.2939409178040275, 0, -kInf, kInf}},
       {1.658396027399438, 0.75296472015362825, -7.6622201456104353, 2.8203607110181554},
       {1.7329678313441481, 0.82243559195233984, 1.0608932429305562},
       {0.12516716127843575, -0.3143170569586069, 0.82044133301473154},
       {-1.5012617678902596, 0.035502288048927966, -2.3779029067026807}},
      {{{0, -1.1154270201226613, 0.15659050918845252, 1.6975120516090532, -1.5707963267948966, 0, -kInf, kInf},
        {0, 2.6588712539464971, -0.62149589996149301, 0.63543029653099858, 1.9358149782467224, 0, -kInf, kInf},
        {0, 1.52968462710444, -0.28688872351121542, 1.5323295907686016, -2.8117128367204134, 0, -kInf, kInf}},
       {2.6926343817734715, -3.2948777852672859, -1.4074464343150108, 2.22619251529082},
       {0.88258176768422858, 0.41452954444229273, -0.06981448658020338},
       {-1.6325377664594312, 0.91334057867064367, -0.029417288667759167},
       {-1.2655569402455371, -2.2480986836184242, -3.0318749227372965}},
      {{{0, 1.0424577309985512, -0.6113757253557891, 0.81329556157751481, 2.8436949903069069, 0, -kInf, kInf},
        {0, -0.68432272052302512, 0, 1.7163028159021749, 0.23858506322623202, 0.028834659257635065, -kInf, kInf},
        {0, 2.5103558073202628, 0, 0.77472475488567993, 0.15304510726319182, -0.0059424354365458787, -kInf, kInf}},
       {1.2952269339340452, -1.1373618032995565, -0.028655284389609292, -1.5007957946871988},
       {-0.58676938142149915, 0.45045575322763226, 0.40056316041325407},
       {1.6186349583263557, 0.80386869282019102, 0.25241589311183676},
       {0.66086387592894003, 0.79698819153162459, -1.8514141068359096}}},
     "2-3-3"},
    // eval_fdp_round_trip case seed 110, pose 98179, unsensed 1-1-3
    {{{{{0, 0.3148115762851651, 0.010584274898957524, 0, -2.7697653059187655, 0, -kInf, kInf},
        {0, 0.063620075608880278, 0.5704611975895939, 1.0266816094333187, 1.7191833255848046, 0, -kInf, kInf},
        {0, -2.7746898840994128, 0, 2.3954137374762432, 0.18026872902185298, 0.10481710061050786, -kInf, kInf}},
       {-2.0021088272936161, 0.98207077811162613, 0.62866990952596824, 0.20551098031643678},
       {0.43092303388933417, 1.4739856130318456, -1.1892804090861866},
       {-1.1063892866066509, -0.81431374096607456, 0.072043799348342263},
       {1.4706059112080991, 3.0407421678095963, -3.0956017145651789}},
      {{{0, 1.4381039358031673, 0, 0.83679296407227755, 0.24733098161480799, 0.20343385019827803, -kInf, kInf},
        {0, -0.63068410364546024, 0.93041595721074644, 0.89133024394304528, 0.62099749331770715, 0, -kInf, kInf},
        {0, 2.0366108051581042, -0.23178791127734188, 1.0379973894539904, -0.35946501360362726, 0, -kInf, kInf}},
       {-0.90251358724531361, 3.0866909994932579, 0.11035970411910023, -2.9414382033217739},
       {0.41260864202289871, 1.049308407187886, 0.72604878230631631},
       {1.2262373578205659, 0.42784968946699076, -0.49464688389415157},
       {-1.5268044774769689, -1.7799734251631385, 0.82383285155083996}},
      {{{0, 2.7127566234136777, -0.97791538439953518, 1.5036704689372467, -1.5707963267948966, 0, -kInf, kInf},
        {0, -1.8111785729739813, 0, 2.1428716402103007, 0.29745847248452534, 0.16902425000541821, -kInf, kInf},
        {0, 0.58765817100506856, 0.63190472119404362, 2.2822375341173067, 1.4550482844957386, 0, -kInf, kInf}},
       {-1.926582436991644, 5.0224145664892372, -1.7697753607081965, 2.6840957837934862},
       {1.3167068982864651, 1.2438816986502492, 0.29721938506925799},
       {0.74789858251345898, -0.95645714969288442, 0.73210693486055378},
       {-2.7326539168322328, -2.928273356377157, 2.7265080232713048}}},
     "1-1-3"},
    // eval_fdp_round_trip case seed 111, pose 61316, unsensed 2-3-2
    {{{{{0, 2.1683097598299392, -0.59536735506304073, 1.8611033667987404, 2.2196387258127768, 0, -kInf, kInf},
        {0, -1.0127140663976251, -0.5291162221062814, 0.73763061996079426, 0.029152812396347372, 0, -kInf, kInf},
        {1, -1.2562176151385009, -0.22263999540438106, 1.4390353916173264, 2.2564559345375743, 0, -1.8122233737748696,
         1.5636042990793957}},
       {-0.29969056493029012, 5.5462917658027955, -2.1748926256471059, 3.0998856737348932},
       {1.1068209868432068, 1.9483087652131856, -1.3185542135557773},
       {-0.075107258689812273, 1.7642319570119831, 0.41798231466599534},
       {-1.0588156821418679, -2.5007958695645462, 0.6660270561930044}},
      {{{0, -3.0814576591498075, 0.45016970850333515, 2.0172291204890596, -2.482744879152937, 0, -kInf, kInf},
        {1, -0.7598739214123662, -0.022366127321912121, 0.66366948400266779, -1.7930718863289223, 0,
         -1.3330615310506209, 1.200585246707367},
        {0, -0.065396952859849478, 0.95014639851821814, 2.4568693555112819, -2.0089427728344855, 0, -kInf, kInf}},
       {-2.2066695064626898, 2.8316497556550946, -3.157491500998499, 0.92548187927714665},
       {-2.0072053188599175, 1.171032271081812, 1.168375162944657},
       {-1.827723793363234, 1.8941988967434642, -0.48420433670857954},
       {3.0293782069949744, -0.48688805987702566, 2.5713799235574495}},
      {{{0, 0.28373293795650056, -0.094599082025927039, 1.3784927399421385, -2.734313351034066, 0, -kInf, kInf},
        {0, -1.5494096161649646, 0, 0.491437823615753, -0.016577765638010167, 0.27077336195240104, -kInf, kInf},
        {1, 1.6288481999180684, -0.4616312961836686, 1.3040476442598801, 1.3703948336556371, 0, -2.5642951490896722,
         0.93037766802089017}},
       {-3.0968525502401931, -2.2047519130713398, -4.1564457726224013, 1.3064690389239111},
       {-0.1245505873845715, -2.4863200963323644, 0.41262662722264226},
       {1.9342716915398679, 0.59617274500044593, -0.84777937277865922},
       {2.0479684898526891, 2.712944529961181, -0.69717295701571391}}},
     "2-3-2"},
};

DesignSample recorded_design(const Recorded& r) {
  DesignSample ds;
  ds.model.name = "recorded";
  for (int i = 0; i < 3; ++i) {
    const RecordedBranch& rb = r.branch[i];
    Branch<double>& b = ds.model.branches[i];
    b.name = std::string(1, char('A' + i));
    for (int j = 0; j < 3; ++j) {
      const double* x = rb.joints[j];
      b.joints[j] = Joint<double>{
          x[0] != 0 ? JointType::prismatic : JointType::revolute, x[1], x[2], x[3], x[4], x[5], x[6], x[7]};
    }
    b.base = {rb.base[0], rb.base[1], rb.base[2], rb.base[3]};
    b.centre_3 = Vec3(rb.centre[0], rb.centre[1], rb.centre[2]);
    b.attachment_P = Vec3(rb.attachment[0], rb.attachment[1], rb.attachment[2]);
    ds.config.q[i] = Vec3(rb.q[0], rb.q[1], rb.q[2]);
  }
  const Data<double> d(ds.model);
  ds.config.p = branch_ends(ds.model, d, ds.config.q);
  return ds;
}

// Each: the eliminant in A's curve reports its roots rough (the trigger of the other two
// eliminants), and fdp() returns the true mode and every mode multi-start Newton finds (an
// even number: the eliminant's real roots come in pairs here).
TEST(Fdp222, IllConditionedEliminantEveryModeFound) {
  std::mt19937 rng(7);
  for (const Recorded& rec : kIllConditioned) {
    const DesignSample ds = recorded_design(rec);
    const Data<double> d(ds.model);
    const Sensed s = sensed_from_name(rec.unsensed);
    const std::string what = std::string("recorded ") + rec.unsensed + " " + std::to_string(&rec - kIllConditioned);
    Joints<double> q0 = ds.config.q;
    std::array<Locus<double>, 3> L;
    for (int b = 0; b < 3; ++b) {
      for (int j = 0; j < 3; ++j)
        if (!s[b][j]) q0[b][j] = 0;
      branch_locus(ds.model, d, b, q0[b], s[b], L[b], 0.1 * Constants<double>::tiny() * d.length_scale);
    }
    ThreeCurvesResult<double> in_a;
    three_curves<double>({L[0].curve(), L[1].curve(), L[2].curve()}, d.edge, d.length_scale, in_a);
    EXPECT_GT(in_a.root_error, 1e-4) << what;
    const Checked c = check(ds.model, d, ds.config, s, rng, 400, what);
    EXPECT_EQ(c.degenerate, 0) << what;
    EXPECT_EQ(c.modes % 2, 0) << what;
    EXPECT_GE(c.modes, 4) << what;
    EXPECT_EQ(c.newton_missed, 0) << what;
  }
}

TEST(Fdp222, RandomDesignsWithRevoluteAndPrismaticUnsensedJoints) {
  std::mt19937 rng(2022);
  int designs = 0, degenerate = 0, max_modes[2] = {0, 0};
  for (int n = 0; n < 200; ++n) {
    const DesignSample ds = random_design_sample(rng);
    const Data<double> d(ds.model);
    const std::vector<Sensed> all = patterns_222();
    const Sensed s = all[std::uniform_int_distribution<int>(0, 26)(rng)];
    bool prismatic = false;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        prismatic = prismatic || (!s[i][j] && ds.model.branches[i].joints[j].type == JointType::prismatic);
    const Checked c =
        check(ds.model, d, ds.config, s, rng, 200, "design " + std::to_string(n) + " " + unsensed_name(s));
    max_modes[prismatic] = std::max(max_modes[prismatic], c.modes);
    degenerate += c.degenerate;
    if (prismatic) {
      EXPECT_LE(c.modes, 12) << "design " << n;
    }
    ++designs;
  }
  std::printf("%d designs (%d flagged degenerate): most modes %d (revolute unsensed), %d (with a prismatic one)\n",
              designs, degenerate, max_modes[0], max_modes[1]);
  EXPECT_LE(degenerate, designs / 10);
}

}  // namespace
}  // namespace parakin
