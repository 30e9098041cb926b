// Input hygiene of the model's loaders: one shared way to open an input file (regular files of
// bounded size only, engine/model/input_file.h), the URDF's XML depth bounded before TinyXML,
// its numbers checked before urdfdom reads them, limits that must be positive, and the IK
// targets CSV read by its header's names.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "engine/model/input_file.h"
#include "engine/model/model.h"
#include "engine/model/pose_csv.h"

namespace armlab {
namespace {

namespace fs = std::filesystem;

std::string Tmp(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("armlab_input_checks_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

std::string ErrorOf(const std::string& xml) {
  try {
    LoadUrdfString(xml, "t.urdf");
  } catch (const ModelError& e) {
    return e.what();
  }
  return "no error";
}

std::string FileError(const std::string& path) {
  try {
    LoadUrdf(path);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "no error";
}

std::string Arm(const std::string& mass, const std::string& ixx, const std::string& effort,
                const std::string& velocity, const std::string& extra = "") {
  return "<robot name=\"r\">" + extra +
         "<link name=\"a\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/>"
         "<child link=\"b\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"" +
         effort + "\" velocity=\"" + velocity +
         "\"/></joint><link name=\"b\"><inertial><mass value=\"" + mass + "\"/><inertia ixx=\"" +
         ixx + "\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link></robot>";
}

bool Has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(InputFile, FifoDeviceAndDirectoryAreRefusedWithoutBlocking) {
  const std::string fifo = Tmp("pipe.urdf");
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  // Before: LoadUrdf blocked in open() until a writer came (for ever).
  std::string e = FileError(fifo);
  EXPECT_TRUE(Has(e, fifo + ": the URDF file is a FIFO (named pipe), not a regular file")) << e;
  e = FileError("/dev/zero");  // before: read until bad_alloc
  EXPECT_TRUE(Has(e, "/dev/zero: the URDF file is a character device")) << e;
  const std::string dir = Tmp("adir");
  fs::create_directories(dir);
  e = FileError(dir);
  EXPECT_TRUE(Has(e, dir + ": the URDF file is a directory")) << e;
  EXPECT_THROW(ReadInputFile(fifo, kScenarioFile), InputFileError);
  EXPECT_FALSE(ReadInputFileIfExists(Tmp("absent.json"), kMetricsFile).has_value());
  EXPECT_THROW(ReadInputFileIfExists(fifo, kMetricsFile), InputFileError);
  fs::remove(fifo);
}

TEST(InputFile, SizeCapIsCheckedBeforeReading) {
  const std::string big = Tmp("big.urdf");
  { std::ofstream(big, std::ios::binary) << "<robot/>"; }
  fs::resize_file(big, kUrdfFile.max_bytes + 1);  // sparse: nothing is written
  const std::string e = FileError(big);
  EXPECT_TRUE(Has(e, big + ": the URDF file is 64.0 MiB, more than the 64.0 MiB")) << e;
  fs::resize_file(big, 8);
  EXPECT_EQ(ReadInputFile(big, kUrdfFile), "<robot/>");
  fs::remove(big);
}

TEST(InputFile, Crc32IsTheZlibOne) {
  EXPECT_EQ(Crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(Crc32("", 0), 0u);
  // In pieces, the same as at once (the slicing and the byte loop agree).
  const std::string s = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(Crc32(s.data(), s.size()), 0x414FA339u);
  EXPECT_EQ(Crc32(s.data() + 5, s.size() - 5, Crc32(s.data(), 5)), 0x414FA339u);
}

TEST(UrdfDepth, DeeplyNestedXmlIsRefusedBeforeTinyXml) {
  // 50,000 levels overflowed the stack inside TinyXML (exit 139).
  std::string nest;
  for (int i = 0; i < 50000; ++i) nest += "<a>";
  for (int i = 0; i < 50000; ++i) nest += "</a>";
  const std::string e = ErrorOf(Arm("1", "1", "1", "1", nest));
  EXPECT_TRUE(Has(e, "t.urdf:1: XML error: elements nested deeper than 256 levels")) << e;
  // Shallower nesting, comments, CDATA and quoted '>' do not count as depth.
  std::string ok;
  for (int i = 0; i < 200; ++i) ok += "<a k=\"x>y\"><!-- <b> --><![CDATA[<c>]]><d/>";
  for (int i = 0; i < 200; ++i) ok += "</a>";
  EXPECT_EQ(LoadUrdfString(Arm("1", "1", "1", "1", ok), "t.urdf").dof(), 1);
}

TEST(UrdfNumbers, NonNumericInertiaIsNamedAsSuch) {
  // Before: "not positive definite (eigenvalues 0 0 0)" or mass "0.000000 is not positive".
  std::string e = ErrorOf(Arm("1", "abc", "1", "1"));
  EXPECT_TRUE(Has(e, "link 'b': <inertial><inertia ixx=\"abc\">: not a number")) << e;
  e = ErrorOf(Arm("1", "1,5", "1", "1"));
  EXPECT_TRUE(Has(e, "<inertia ixx=\"1,5\">: not a number")) << e;
  e = ErrorOf(Arm("1", "1e309", "1", "1"));
  EXPECT_TRUE(Has(e, "<inertia ixx=\"1e309\">: out of the range of a double")) << e;
  e = ErrorOf(Arm("1", "", "1", "1"));
  EXPECT_TRUE(Has(e, "<inertia ixx=\"\">: empty, expected a number")) << e;
  e = ErrorOf(Arm("abc", "1", "1", "1"));
  EXPECT_TRUE(Has(e, "link 'b': <inertial><mass value=\"abc\">: not a number")) << e;
  e = ErrorOf(Arm("1", "1", "1", "1x"));
  EXPECT_TRUE(Has(e, "joint 'j': <limit velocity=\"1x\">: not a number")) << e;
  e = ErrorOf(Arm(" 2 ", "1", "1", "1"));  // urdfdom reads it as 0
  EXPECT_TRUE(Has(e, "<mass value=\" 2 \">: not a number (spaces around it)")) << e;
  EXPECT_EQ(LoadUrdfString(Arm("2", "1.5e-1", "3", "4"), "t.urdf").bodies[0].mass, 2.0);
}

TEST(UrdfLimits, NonPositiveVelocityOrEffortIsRefusedNotUnlimited) {
  // Before: velocity or effort 0 / -1 meant an unlimited joint in the simulation.
  for (const char* v : {"0", "-1"}) {
    std::string e = ErrorOf(Arm("1", "1", "1", v));
    EXPECT_TRUE(Has(e, "joint 'j': <limit velocity=\"" + std::string(v) + "\">: must be positive"))
        << e;
    e = ErrorOf(Arm("1", "1", v, "1"));
    EXPECT_TRUE(Has(e, "joint 'j': <limit effort=\"" + std::string(v) + "\">: must be positive"))
        << e;
  }
  const ArmModel m = LoadUrdfString(Arm("1", "1", "3", "4"), "t.urdf");
  EXPECT_EQ(m.joints[0].limits.velocity, 4.0);
  EXPECT_EQ(m.joints[0].limits.effort, 3.0);
}

std::string CsvError(const std::string& text) {
  std::istringstream in(text);
  try {
    ReadPoseCsv(in, "t.csv");
  } catch (const ModelError& e) {
    return e.what();
  }
  return "no error";
}

TEST(PoseCsv, ColumnsAreReadByTheirHeaderNames) {
  // Before: the header was skipped and the columns read as x,y,z,qw,qx,qy,qz regardless.
  std::istringstream in("qw,qx,qy,qz,z,y,x\n1,0,0,0,0.3,0.2,0.1\n");
  const auto poses = ReadPoseCsv(in, "t.csv");
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_EQ(poses[0].translation(), Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_TRUE(poses[0].linear().isIdentity(1e-15));
  std::string e = CsvError("x,y,z,qw,qx,qy,w\n0,0,0,1,0,0,0\n");
  EXPECT_TRUE(Has(e, "t.csv: line 1: column 7 of the header: 'w' is not one of")) << e;
  e = CsvError("x,y,z,qw,qx,qy,x\n0,0,0,1,0,0,0\n");
  EXPECT_TRUE(Has(e, "the header names 'x' twice")) << e;
  e = CsvError("x,y,z,qw\n0,0,0,1\n");
  EXPECT_TRUE(Has(e, "the header has 4 columns")) << e;
}

TEST(PoseCsv, NulInsideANumberIsRefused) {
  // Before: "0.1\0" "99" read as 0.1.
  std::string row = "0.1";
  row += '\0';
  row += "99,0,0,1,0,0,0\n";
  const std::string e = CsvError(row);
  EXPECT_TRUE(Has(e, "t.csv: line 1: column 1 (x): expected a finite number")) << e;
  EXPECT_TRUE(Has(e, "(with a NUL byte)")) << e;
}

}  // namespace
}  // namespace armlab
